// Fuzz the link model: arbitrary fault settings, write sizes, write times and advance times.
// Invariants: no crash; delivered bytes come out in time order, never before the time asked,
// never faster than the wire; byte accounting adds up.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "sim/link_model.hpp"

namespace {

double unit(std::uint8_t b) {
  return b / 255.0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hoverlink::sim;
  if (size < 8) {
    return 0;
  }
  LinkConfig c;
  c.xbee.ro_chars = data[0] % 8;
  c.xbee.max_packet_bytes = 1 + data[1] % 120;
  c.xbee.input_buffer_bytes = c.xbee.max_packet_bytes + data[2];
  c.xbee.attempt_loss_probability = unit(data[3]) * 0.5;
  LinkFaults f;
  f.bit_flip_probability = unit(data[4]) * 0.2;
  f.insert_probability = unit(data[5]) * 0.2;
  f.delete_probability = unit(data[6]) * 0.2;
  f.write_loss_probability = unit(data[7]) * 0.2;
  LinkDirection d(c, f, data[0]);
  std::vector<TimedByte> out;
  double t = 0.0;
  std::size_t written = 0;
  std::size_t i = 8;
  while (i + 2 <= size) {
    t += data[i] * 1e-4;  // 0 .. 25.5 ms
    const std::size_t n = std::min<std::size_t>(data[i + 1] % 64, size - i - 2);
    d.write(t, std::span<const std::uint8_t>(data + i + 2, n));
    written += n;
    i += 2 + n;
    const std::size_t before = out.size();
    d.advance_to(t, out);
    for (std::size_t k = before; k < out.size(); ++k) {
      if (out[k].t_s > t + 1e-12) std::abort();
    }
  }
  d.advance_to(t + 100.0, out);
  for (std::size_t k = 1; k < out.size(); ++k) {
    if (out[k].t_s < out[k - 1].t_s + d.char_time_s() * (1 - 1e-9)) std::abort();
  }
  const auto& s = d.stats();
  if (s.bytes_written != written) std::abort();
  if (s.bytes_delivered != out.size()) std::abort();
  if (out.size() > written + s.bytes_inserted) std::abort();
  return 0;
}
