// The hot path allocates nothing: scan_frame, for_each_rigid_body, the time mapping and the
// sample, per datagram. Counted with a replaced global operator new (this program only).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "natnet/frame_builder.hpp"
#include "natnet/parser.hpp"
#include "natnet/sample.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) {
    return p;
  }
  throw std::bad_alloc();
}
// GCC pairs the inlined replacement new with this free() and warns; they do match.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

namespace hoverlink::natnet {
namespace {

TEST(NatNetHotPath, ScanAndVisitDoNotAllocate) {
  for (const Version v : {Version{2, 5, 0, 0}, Version{2, 9, 0, 0}, Version{3, 0, 0, 0},
                          Version{4, 1, 0, 0}, Version{4, 2, 0, 0}}) {
    FrameBuilder b(v);
    for (int i = 1; i <= 20; ++i) {
      b.add_rigid_body(i, "body" + std::to_string(i));
    }
    std::vector<std::uint8_t> d;
    ASSERT_EQ(b.encode_next_frame(std::chrono::seconds(3), d), EncodeStatus::ok);
    const auto rx = std::chrono::steady_clock::now();
    const long before = g_allocations.load();
    auto info = scan_frame(d, v);
    ASSERT_TRUE(info);
    const ExposureTime t = map_exposure_time(info->suffix, v, b.clock_frequency_hz(), rx);
    int n = 0;
    for_each_rigid_body(d, *info, [&](const RigidBodyView& rb) {
      const RigidBodySample s = make_sample(rb, *info, "body", t, rx);
      n += s.tracking_valid ? 1 : 0;
    });
    FrameVisitor nothing;
    ASSERT_TRUE(visit_frame(d, v, nothing));
    auto bad = scan_frame(std::span<const std::uint8_t>(d.data(), d.size() - 1), v);  // errors too
    EXPECT_FALSE(bad);
    EXPECT_EQ(g_allocations.load() - before, 0) << v.to_string();
    EXPECT_EQ(n, 20);
    // The counter works: the full decode into structs does allocate.
    const long full = g_allocations.load();
    ASSERT_TRUE(decode_frame(d, v));
    EXPECT_GT(g_allocations.load() - full, 20);
  }
}

}  // namespace
}  // namespace hoverlink::natnet
