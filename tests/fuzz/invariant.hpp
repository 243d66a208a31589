// The fuzz targets' invariant check: a broken invariant aborts, which libFuzzer reports as a crash
// with the input that caused it.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace hoverlink::fuzz {

inline void require(bool ok, const char* what) {
  if (!ok) {
    (void)std::fprintf(stderr, "invariant broken: %s\n", what);
    std::abort();
  }
}

}  // namespace hoverlink::fuzz
