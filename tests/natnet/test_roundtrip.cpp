// Encoder -> decoder round trips for every supported version, byte-exactness against the real
// packets, the frame builder the emulator uses, and the time mapping.
#include <gtest/gtest.h>

#include "natnet/encoder.hpp"
#include "natnet/frame_builder.hpp"
#include "natnet/parser.hpp"
#include "natnet/sample.hpp"
#include "test_support.hpp"

namespace hoverlink::natnet {
namespace {

const std::vector<Version>& all_versions() {
  static const std::vector<Version> v = {{2, 5, 0, 0}, {2, 6, 0, 0},  {2, 7, 0, 0},  {2, 8, 0, 0},
                                         {2, 9, 0, 0}, {2, 10, 0, 0}, {2, 11, 0, 0}, {3, 0, 0, 0},
                                         {3, 1, 0, 0}, {4, 0, 0, 0},  {4, 1, 0, 0},  {4, 2, 0, 0},
                                         {4, 3, 0, 0}};
  return v;
}

class EveryVersion : public ::testing::TestWithParam<Version> {};

TEST_P(EveryVersion, FrameRoundTripsExactly) {
  const Version v = GetParam();
  const FrameOfData f = test::rich_frame();
  std::vector<std::uint8_t> d;
  ASSERT_EQ(encode_frame(f, v, d), EncodeStatus::ok);
  auto got = decode_frame(d, v, DecodeOptions{.strict = true});
  ASSERT_TRUE(got) << got.error().message();
  EXPECT_EQ(*got, normalized(f, v));
  // Re-encoding what was decoded gives the same bytes.
  std::vector<std::uint8_t> again;
  ASSERT_EQ(encode_frame(*got, v, again), EncodeStatus::ok);
  EXPECT_EQ(again, d);
  // The allocation-free path sees the same frame.
  auto info = scan_frame(d, v);
  ASSERT_TRUE(info) << info.error().message();
  EXPECT_EQ(info->frame_number, f.frame_number);
  EXPECT_EQ(info->suffix, got->suffix);
  EXPECT_EQ(info->rigid_bodies, 2U);
  EXPECT_EQ(info->skeletons, 2U);
  EXPECT_EQ(info->assets, v.at_least(4, 1) ? 1U : 0U);
  EXPECT_EQ(info->force_plates, v.at_least(2, 9) ? 1U : 0U);
  EXPECT_EQ(info->devices, v.at_least(2, 11) ? 2U : 0U);
  std::vector<std::int32_t> ids;
  for_each_rigid_body(d, *info, [&](const RigidBodyView& rb) {
    ids.push_back(rb.id);
    EXPECT_EQ(rb.tracking_valid(), v.at_least(2, 6) && rb.id == 3);
  });
  EXPECT_EQ(ids, (std::vector<std::int32_t>{3, 4}));
}

TEST_P(EveryVersion, ModelDefRoundTripsExactly) {
  const Version v = GetParam();
  const ModelDef def = test::rich_model_def();
  std::vector<std::uint8_t> d;
  ASSERT_EQ(encode_model_def(def, v, d), EncodeStatus::ok);
  auto got = decode_model_def(d, v);
  ASSERT_TRUE(got) << got.error().message();
  EXPECT_EQ(*got, normalized(def, v));
  EXPECT_EQ(got->datasets.size(), v.at_least(3, 0) ? 7U : 5U);
  std::vector<std::uint8_t> again;
  ASSERT_EQ(encode_model_def(*got, v, again), EncodeStatus::ok);
  EXPECT_EQ(again, d);
}

TEST_P(EveryVersion, ServerInfoRoundTripsExactly) {
  const Version v = GetParam();
  FrameBuilder b(v, 3'000'000'000ULL);
  const ServerInfo s = b.server_info(1511, true, {239, 255, 42, 99});
  std::vector<std::uint8_t> d;
  ASSERT_EQ(encode_server_info(s, d), EncodeStatus::ok);
  EXPECT_EQ(d.size(), v.at_least(3, 0) ? 4U + 279U : 4U + 264U);
  auto got = decode_server_info(d);
  ASSERT_TRUE(got) << got.error().message();
  EXPECT_EQ(*got, s);
  EXPECT_EQ(got->clock_frequency_hz, v.at_least(3, 0) ? 3'000'000'000ULL : 0U);
}

TEST_P(EveryVersion, FrameBuilderFramesDecode) {
  const Version v = GetParam();
  FrameBuilder b(v);
  b.add_rigid_body(1, "quad");
  b.add_rigid_body(2, "payload", {{0.1F, 0, 0}, {0, 0.1F, 0}, {0, 0, 0.1F}, {0.1F, 0.1F, 0}});
  ASSERT_TRUE(b.set_rigid_body(1, {0.5F, 1.0F, -0.25F}, {0, 0.38268343F, 0, 0.9238795F}, true));
  ASSERT_TRUE(b.set_rigid_body(2, {0, 0, 0}, {0, 0, 0, 1}, false));
  EXPECT_FALSE(b.set_rigid_body(3, {}, {}, true));
  std::vector<std::uint8_t> d;
  ASSERT_EQ(b.encode_next_frame(std::chrono::seconds(10), d), EncodeStatus::ok);
  auto f = decode_frame(d, v);
  ASSERT_TRUE(f) << f.error().message();
  EXPECT_EQ(f->frame_number, 1);
  ASSERT_EQ(f->rigid_bodies.size(), 2U);
  EXPECT_EQ(f->rigid_bodies[0].position, (Vec3f{0.5F, 1.0F, -0.25F}));
  EXPECT_EQ(f->rigid_bodies[0].tracking_valid(), v.at_least(2, 6));
  EXPECT_FALSE(f->rigid_bodies[1].tracking_valid());
  EXPECT_EQ(f->labeled_markers.size(), 7U);
  EXPECT_EQ(f->labeled_markers[0].model_id(), 1);
  EXPECT_EQ(f->labeled_markers[0].marker_id(), 1);
  EXPECT_EQ(f->rigid_bodies[0].markers.size(), v.at_least(3, 0) ? 0U : 3U);
  // The first frame after adding bodies says the models changed; the next does not.
  EXPECT_EQ(f->suffix.models_changed(), v.at_least(2, 6));
  ASSERT_EQ(b.encode_next_frame(std::chrono::seconds(11), d), EncodeStatus::ok);
  f = decode_frame(d, v);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->frame_number, 2);
  EXPECT_FALSE(f->suffix.models_changed());
  auto def = decode_model_def(
      [&] {
        std::vector<std::uint8_t> m;
        EXPECT_EQ(encode_model_def(b.model_def(), v, m), EncodeStatus::ok);
        return m;
      }(),
      v);
  ASSERT_TRUE(def) << def.error().message();
  ASSERT_NE(def->rigid_body(2), nullptr);
  EXPECT_EQ(def->rigid_body(2)->name, "payload");
  EXPECT_EQ(def->rigid_body(2)->markers.size(), v.at_least(3, 0) ? 4U : 0U);
}

INSTANTIATE_TEST_SUITE_P(NatNet, EveryVersion, ::testing::ValuesIn(all_versions()),
                         [](const ::testing::TestParamInfo<Version>& p) {
                           return "v" + std::to_string(p.param.major) + "_" +
                                  std::to_string(p.param.minor);
                         });

// Decoding a real packet and encoding it again gives the packet back, byte for byte: the
// encoder writes the SDK layout, not merely something this decoder accepts.
TEST(NatNetByteExact, RealFramesReEncodeToTheSameBytes) {
  const std::vector<std::pair<std::string, Version>> files = {
      {"frame-motive-1.5.0-001.bin", {2, 5, 0, 0}}, {"frame-motive-1.5.0-002.bin", {2, 5, 0, 0}},
      {"frame-motive-1.7.2-001.bin", {2, 7, 0, 0}}, {"frame-motive-1.7.2-002.bin", {2, 7, 0, 0}},
      {"frame-motive-1.9.0-001.bin", {2, 9, 0, 0}}, {"frame-motive-1.9.0-002.bin", {2, 9, 0, 0}}};
  for (const auto& [name, v] : files) {
    const auto d = test::fixture(name);
    auto f = decode_frame(d, v);
    ASSERT_TRUE(f) << name;
    std::vector<std::uint8_t> out;
    ASSERT_EQ(encode_frame(*f, v, out), EncodeStatus::ok);
    EXPECT_EQ(out, d) << name;
  }
}

TEST(NatNetByteExact, RealServerInfoReEncodesToTheSameFields) {
  for (const char* name :
       {"frame-motive-1.5.0-000.bin", "frame-motive-1.7.2-000.bin", "frame-motive-1.9.0-000.bin"}) {
    const auto d = test::fixture(name);
    auto s = decode_server_info(d);
    ASSERT_TRUE(s);
    std::vector<std::uint8_t> out;
    ASSERT_EQ(encode_server_info(*s, out), EncodeStatus::ok);
    ASSERT_EQ(out.size(), d.size());
    // The name field may hold garbage after its NUL; everything else is identical.
    const std::size_t name_end = 4 + s->app_name.size() + 1;
    EXPECT_TRUE(
        std::equal(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(name_end), d.begin()));
    EXPECT_TRUE(std::equal(out.begin() + 260, out.end(), d.begin() + 260));
  }
}

TEST(NatNetByteExact, RigidBodiesAre38BytesFrom30AndSectionsAreSizedFrom41) {
  FrameOfData one;
  one.rigid_bodies.resize(1);
  FrameOfData two;
  two.rigid_bodies.resize(2);
  std::vector<std::uint8_t> a;
  std::vector<std::uint8_t> b;
  for (const Version v :
       {Version{3, 0, 0, 0}, Version{3, 1, 0, 0}, Version{4, 0, 0, 0}, Version{4, 1, 0, 0}}) {
    ASSERT_EQ(encode_frame(one, v, a), EncodeStatus::ok);
    ASSERT_EQ(encode_frame(two, v, b), EncodeStatus::ok);
    EXPECT_EQ(b.size() - a.size(), 38U);
  }
  // An empty frame: 3.0 = frame 4 + 7 counts 28 + timecode 8 + timestamp 8 + 3 stamps 24
  // + params 2 + end tag 4; 4.1 adds 8 section sizes, the asset count and 8 bytes of
  // precision timestamp.
  ASSERT_EQ(encode_frame(FrameOfData{}, {3, 0, 0, 0}, a), EncodeStatus::ok);
  EXPECT_EQ(a.size(), 4U + 4 + 28 + 8 + 8 + 24 + 2 + 4);
  ASSERT_EQ(encode_frame(FrameOfData{}, {4, 1, 0, 0}, a), EncodeStatus::ok);
  EXPECT_EQ(a.size(), 4U + 4 + 32 + 32 + 8 + 8 + 24 + 8 + 2 + 4);
  // 2.5: frame 4 + 6 counts (no force plates, no devices) + latency 4 + timecode 8 + tag 4.
  ASSERT_EQ(encode_frame(FrameOfData{}, {2, 5, 0, 0}, a), EncodeStatus::ok);
  EXPECT_EQ(a.size(), 4U + 4 + 20 + 4 + 8 + 4);
}

TEST(NatNetEncode, OversizedFramesAreRefused) {
  FrameOfData f;
  f.legacy_markers.resize(6000);  // 72 kB
  std::vector<std::uint8_t> d;
  EXPECT_EQ(encode_frame(f, {3, 0, 0, 0}, d), EncodeStatus::too_large);
  EXPECT_TRUE(d.empty());
  EXPECT_EQ(encode_frame(f, {2, 4, 0, 0}, d), EncodeStatus::unsupported_version);
}

// ---- time mapping ---------------------------------------------------------------------------

TEST(NatNetTime, HighResolutionTicksGiveExposureTime) {
  using namespace std::chrono;
  FrameSuffix s;
  const std::uint64_t hz = 10'000'000;
  s.camera_mid_exposure = 50 * hz;
  s.camera_data_received = 50 * hz + 25'000;  // 2.5 ms
  s.transmit = 50 * hz + 40'000;              // 4 ms after exposure
  const auto rx = steady_clock::time_point(seconds(1000));
  const ExposureTime t = map_exposure_time(s, {3, 0, 0, 0}, hz, rx);
  EXPECT_EQ(t.source, LatencySource::high_res_ticks);
  EXPECT_EQ(t.system_latency, microseconds(4000));
  EXPECT_EQ(t.software_latency, microseconds(1500));
  EXPECT_EQ(t.mid_exposure, rx - microseconds(4000));
  // Implausible stamps (transmit before exposure, or seconds of latency, or no frequency)
  // leave the receive time and say so.
  s.transmit = s.camera_mid_exposure - 1;
  EXPECT_EQ(map_exposure_time(s, {3, 0, 0, 0}, hz, rx).source, LatencySource::none);
  s.transmit = s.camera_mid_exposure + 2 * hz;
  EXPECT_EQ(map_exposure_time(s, {4, 1, 0, 0}, hz, rx).mid_exposure, rx);
  EXPECT_EQ(map_exposure_time(s, {4, 1, 0, 0}, 0, rx).source, LatencySource::none);
}

TEST(NatNetTime, TwoXUsesThePlausibleLatencyField) {
  using namespace std::chrono;
  const auto rx = steady_clock::time_point(seconds(1000));
  FrameSuffix s;
  s.latency = 0.004F;
  const ExposureTime t = map_exposure_time(s, {2, 9, 0, 0}, 0, rx);
  EXPECT_EQ(t.source, LatencySource::latency_field);
  EXPECT_NEAR(duration<double>(t.system_latency).count(), 0.004, 1e-7);
  // Motive 1.x puts a time since start in the field (the fixtures: ~775 s, ~3427 s).
  auto f = decode_frame(test::fixture("frame-motive-1.7.2-001.bin"), {2, 7, 0, 0});
  ASSERT_TRUE(f);
  EXPECT_GT(f->suffix.latency, 100.0F);
  const ExposureTime u = map_exposure_time(f->suffix, {2, 7, 0, 0}, 0, rx);
  EXPECT_EQ(u.source, LatencySource::none);
  EXPECT_EQ(u.mid_exposure, rx);
}

TEST(NatNetTime, TicksConvertExactly) {
  using namespace std::chrono;
  EXPECT_EQ(ticks_to_duration(10'000'000, 10'000'000), seconds(1));
  EXPECT_EQ(ticks_to_duration(3'000'000'001ULL, 3'000'000'000ULL), seconds(1));
  EXPECT_EQ(ticks_to_duration(15, 10), milliseconds(1500));
  EXPECT_EQ(ticks_to_duration(5, 0), nanoseconds(0));
  FrameBuilder b({3, 0, 0, 0}, 10'000'000);
  EXPECT_EQ(b.ticks(milliseconds(1500)), 15'000'000U);
}

TEST(NatNetTime, FrameBuilderStampsRoundTripToTheExposure) {
  using namespace std::chrono;
  FrameBuilder b({4, 1, 0, 0}, 10'000'000);
  b.add_rigid_body(1, "quad");
  b.set_latencies(microseconds(3000), microseconds(1000));
  std::vector<std::uint8_t> d;
  ASSERT_EQ(b.encode_next_frame(seconds(20), d), EncodeStatus::ok);
  auto info = scan_frame(d, b.version());
  ASSERT_TRUE(info);
  const auto rx = steady_clock::time_point(seconds(500));
  const ExposureTime t = map_exposure_time(info->suffix, b.version(), b.clock_frequency_hz(), rx);
  EXPECT_EQ(t.system_latency, microseconds(4000));
  EXPECT_EQ(t.software_latency, microseconds(1000));
  EXPECT_NEAR(info->suffix.timestamp, 20.0 - 0.004, 1e-9);
  int n = 0;
  for_each_rigid_body(d, *info, [&](const RigidBodyView& rb) {
    const RigidBodySample s = make_sample(rb, *info, "quad", t, rx);
    EXPECT_EQ(s.mid_exposure, rx - microseconds(4000));
    EXPECT_TRUE(s.tracking_valid);
    EXPECT_EQ(s.name, "quad");
    ++n;
  });
  EXPECT_EQ(n, 1);
}

TEST(NatNetSample, ValidityBefore26ComesFromTheQuaternion) {
  RigidBodyView v;
  v.orientation = {0, 0, 0, 1};
  EXPECT_TRUE(tracking_valid(v, {2, 5, 0, 0}));
  v.orientation = {0, 0, 0, 0};
  EXPECT_FALSE(tracking_valid(v, {2, 5, 0, 0}));
  v.orientation = {0, 0, 0, 1};
  v.params = 0;
  EXPECT_FALSE(tracking_valid(v, {3, 0, 0, 0}));  // from 2.6 the flag decides
  v.params = 1;
  EXPECT_TRUE(tracking_valid(v, {3, 0, 0, 0}));
}

}  // namespace
}  // namespace hoverlink::natnet
