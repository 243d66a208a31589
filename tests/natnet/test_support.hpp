// Helpers shared by the NatNet tests.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "natnet/types.hpp"

namespace hoverlink::natnet::test {

inline std::vector<std::uint8_t> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error("cannot open " + path.string());
  }
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::vector<std::uint8_t> fixture(const std::string& name) {
  return read_file(std::filesystem::path(HOVERLINK_FIXTURES_DIR) / "natnet-v2" / name);
}

// Sets the header's payload size to match the datagram.
inline void fix_header(std::vector<std::uint8_t>& d) {
  const auto n = static_cast<std::uint16_t>(d.size() - 4);
  std::memcpy(d.data() + 2, &n, 2);
}

inline void put_i32(std::vector<std::uint8_t>& d, std::size_t at, std::int32_t v) {
  std::memcpy(d.data() + at, &v, 4);
}

// A frame with something in every section, for round trips.
inline FrameOfData rich_frame(int seed = 1) {
  FrameOfData f;
  const auto s = static_cast<float>(seed);
  f.frame_number = 1000 + seed;
  f.marker_sets = {
      {"all", {{0.1F, 0.2F, 0.3F}, {0.4F, 0.5F, 0.6F}}}, {"quad", {{1.5F, -2.5F, s}}}, {"", {}}};
  f.legacy_markers = {{7.0F, 8.0F, 9.0F}};
  RigidBody rb;
  rb.id = 3;
  rb.position = {0.25F, 1.0F, -0.5F};
  rb.orientation = {0.0F, 0.7071068F, 0.0F, 0.7071068F};
  rb.markers = {{{0.3F, 1.0F, -0.5F}, 1, 0.014F}, {{0.2F, 1.0F, -0.45F}, 2, 0.015F}};
  rb.mean_error = 0.00042F;
  rb.params = rigid_body_flags::tracking_valid;
  RigidBody lost = rb;
  lost.id = 4;
  lost.params = 0;
  lost.markers.clear();
  f.rigid_bodies = {rb, lost};
  Skeleton sk;
  sk.id = 2;
  RigidBody bone = rb;
  bone.id = (2 << 16) | 1;
  sk.bones = {bone, bone};
  f.skeletons = {sk, Skeleton{5, {}}};
  Asset a;
  a.id = 9;
  a.rigid_bodies = {{11, {1, 2, 3}, {0, 0, 0, 1}, 0.001F, 1}};
  a.markers = {{12, {4, 5, 6}, 0.02F, marker_flags::active, 0.0003F}};
  f.assets = {a};
  f.labeled_markers = {
      {(3 << 16) | 1,
       {0.3F, 1.0F, -0.5F},
       0.014F,
       static_cast<std::int16_t>(marker_flags::model_solved | marker_flags::has_model),
       0.0002F},
      {7, {1, 1, 1}, 0.01F, marker_flags::unlabeled, 0.0F}};
  f.force_plates = {{1, {{1.0F, 2.0F, 3.0F}, {}, {4.0F}}}};
  f.devices = {{2, {{5.0F, 6.0F}}}, {3, {}}};
  f.suffix.latency = 0.004F;
  f.suffix.timecode = 0x01020304;
  f.suffix.timecode_subframe = 5;
  f.suffix.timestamp = 123.456789;
  f.suffix.camera_mid_exposure = 10'000'000ULL * 123;
  f.suffix.camera_data_received = 10'000'000ULL * 123 + 25'000;
  f.suffix.transmit = 10'000'000ULL * 123 + 40'000;
  f.suffix.precision_timestamp_s = 1700000000;
  f.suffix.precision_timestamp_frac = 12345;
  f.suffix.params = frame_flags::recording | frame_flags::models_changed;
  return f;
}

inline ModelDef rich_model_def() {
  ModelDef d;
  d.datasets.emplace_back(MarkerSetDescription{"all", {"quad_1", "quad_2", "quad_3"}});
  RigidBodyDescription rb;
  rb.name = "quad";
  rb.id = 3;
  rb.parent_id = -1;
  rb.offset = {0.01F, 0.02F, 0.03F};
  rb.rotation_offset = {0, 0, 0.38268343F, 0.9238795F};
  rb.markers = {{{0.05F, 0, 0}, 11, "Marker1"}, {{-0.025F, 0, 0.0433F}, 12, "Marker2"}};
  d.datasets.emplace_back(rb);
  SkeletonDescription sk{"walker", 2, {rb, rb}};
  d.datasets.emplace_back(sk);
  ForcePlateDescription fp;
  fp.id = 1;
  fp.serial_number = "FP-123";
  fp.width = 0.6F;
  fp.length = 0.4F;
  fp.origin = {1, 2, 3};
  for (std::size_t i = 0; i < fp.calibration_matrix.size(); ++i) {
    fp.calibration_matrix[i] = static_cast<float>(i) * 0.5F;
  }
  fp.corners[5] = 2.5F;
  fp.plate_type = 2;
  fp.channel_data_type = 1;
  fp.channel_names = {"Fx", "Fy", "Fz"};
  d.datasets.emplace_back(fp);
  d.datasets.emplace_back(DeviceDescription{4, "daq", "SN9", 1, 2, {"a0", "a1"}});
  d.datasets.emplace_back(CameraDescription{"cam1", {1, 2, 3}, {0, 0, 0, 1}});
  AssetDescription asset;
  asset.name = "trained";
  asset.type = 1;
  asset.id = 9;
  asset.rigid_bodies = {rb};
  asset.markers = {{"m1", 12, {4, 5, 6}, 0.02F, 3}};
  d.datasets.emplace_back(asset);
  return d;
}

}  // namespace hoverlink::natnet::test
