// RAM the shim needs: all of its state is one hl_shim (no heap, no writable statics: see the
// shim_symbols check), and its stack is bounded (shim_stack check). This test reports the size.
#include <gtest/gtest.h>

#include <cstdio>

#include "hoverlink/shim/host_hal.h"
#include "hoverlink/shim/shim.h"

TEST(ShimRam, StateIsOneBoundedStruct) {
  const std::size_t total = sizeof(hl_shim);
  std::printf("RAM: sizeof(hl_shim) = %zu bytes\n", total);
  std::printf("  of which hl_link (protocol endpoint, frame buffers) = %zu\n", sizeof(hl_link));
  std::printf("  of which hl_shim_config (set in force, mixer) = %zu\n", sizeof(hl_shim_config));
  std::printf("  of which staged parameter pages = %zu\n", sizeof(float) * HL_PARAM_COUNT);
  std::printf("  of which PARAMS_ACK queue = %zu\n", sizeof(hl_params_ack) * HL_SHIM_ACK_QUEUE);
  std::printf("  of which transmit buffer = %zu\n",
              static_cast<std::size_t>(HL_MAX_WIRE_FRAME + 1u));
  std::printf("host only: sizeof(hl_host_vehicle) = %zu bytes\n", sizeof(hl_host_vehicle));
  RecordProperty("sizeof_hl_shim", static_cast<int>(total));
  // The RCM4300 has 512 KB of SRAM; a budget far below it keeps the shim honest.
  EXPECT_LE(total, 2048u);
}
