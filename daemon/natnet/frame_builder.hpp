// The pure half of the Motive emulator: a scene of rigid bodies and the NatNet packets Motive
// would send for it (SERVERINFO, MODELDEF, FRAMEOFDATA) in any supported version. No sockets,
// no clock: the caller passes the server-clock time of each frame, so the simulator's batch
// mode can run it on a virtual clock.
//
// What a frame holds, like Motive: marker sets ("all" and one per rigid body), each body's
// markers as labeled markers (id = body id << 16 | marker index + 1, flags model solved + has
// model), the rigid bodies (with inline markers before 3.0), frame timing from the given time:
// camera_mid_exposure = t - exposure_to_received - received_to_transmit, data_received
// = t - received_to_transmit, transmit = t, in ticks of clock_frequency_hz; timestamp = the
// mid-exposure time in seconds; 2.x latency field = exposure-to-transmit in seconds.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "natnet/encoder.hpp"
#include "natnet/types.hpp"
#include "natnet/version.hpp"

namespace hoverlink::natnet {

struct SceneRigidBody {
  std::int32_t id = 0;
  std::string name;
  std::vector<Vec3f> marker_offsets;  // body frame, m
  Vec3f position;                     // m, Motive axes
  Quatf orientation;                  // qx, qy, qz, qw
  bool tracking_valid = true;
  float mean_error = 0.0002F;  // m
};

class FrameBuilder {
 public:
  explicit FrameBuilder(Version version = Version{4, 1, 0, 0},
                        std::uint64_t clock_frequency_hz = 10'000'000);

  [[nodiscard]] Version version() const { return version_; }
  void set_version(Version v) { version_ = v; }
  [[nodiscard]] std::uint64_t clock_frequency_hz() const { return clock_hz_; }

  // Adds (or replaces) a rigid body; the next frame says "models changed". Default markers: a
  // 3-marker triangle of 5 cm.
  void add_rigid_body(std::int32_t id, std::string name, std::vector<Vec3f> marker_offsets = {});
  bool remove_rigid_body(std::int32_t id);
  // The pose of a rigid body in Motive axes; false when no such id was added.
  bool set_rigid_body(std::int32_t id, Vec3f position, Quatf orientation, bool tracking_valid,
                      std::optional<float> mean_error = std::nullopt);
  [[nodiscard]] const std::vector<SceneRigidBody>& rigid_bodies() const { return bodies_; }

  // Exposure -> camera data received -> transmit, as Motive reports them.
  void set_latencies(std::chrono::nanoseconds exposure_to_received,
                     std::chrono::nanoseconds received_to_transmit);
  void set_recording(bool recording) { recording_ = recording; }
  // The number the next frame gets (a restarted Motive starts again from a low number).
  void set_next_frame_number(std::int32_t n) { next_frame_ = n; }
  [[nodiscard]] std::int32_t next_frame_number() const { return next_frame_; }
  // Forces "models changed" on the next frame.
  void mark_models_changed() { models_changed_ = true; }

  [[nodiscard]] ServerInfo server_info(std::uint16_t data_port, bool multicast,
                                       std::array<std::uint8_t, 4> group,
                                       std::string app_name = "Motive",
                                       std::array<std::uint8_t, 4> app_version = {3, 1, 0,
                                                                                  0}) const;
  [[nodiscard]] ModelDef model_def() const;
  // The next frame, transmitted at server-clock time `transmit_time` (since the server clock's
  // epoch, i.e. tick 0). Advances the frame number.
  FrameOfData next_frame(std::chrono::nanoseconds transmit_time);
  EncodeStatus encode_next_frame(std::chrono::nanoseconds transmit_time,
                                 std::vector<std::uint8_t>& out);

  [[nodiscard]] std::uint64_t ticks(std::chrono::nanoseconds t) const;

 private:
  Version version_;
  std::uint64_t clock_hz_;
  std::vector<SceneRigidBody> bodies_;
  std::chrono::nanoseconds exposure_to_received_ = std::chrono::microseconds(2500);
  std::chrono::nanoseconds received_to_transmit_ = std::chrono::microseconds(1500);
  std::int32_t next_frame_ = 1;
  bool recording_ = false;
  bool models_changed_ = false;
  FrameOfData frame_;  // reused between frames (keeps its capacity)
};

}  // namespace hoverlink::natnet
