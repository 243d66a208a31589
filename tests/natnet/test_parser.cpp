// The decoders against the real NatNet 2.x packets (tests/fixtures/natnet-v2) and against
// malformed input: truncated at every byte, extended, garbage, bad counts, unknown datasets.
#include <gtest/gtest.h>

#include <random>

#include "natnet/encoder.hpp"
#include "natnet/parser.hpp"
#include "test_support.hpp"

namespace hoverlink::natnet {
namespace {

using test::fixture;

struct FixtureCase {
  std::string prefix;
  Version version;
  std::int32_t first_frame;
  std::string second_marker_set;
  std::size_t legacy_markers;
};

const MarkerSet* marker_set(const FrameOfData& f, const std::string& name) {
  for (const auto& ms : f.marker_sets) {
    if (ms.name == name) {
      return &ms;
    }
  }
  return nullptr;
}

const std::vector<FixtureCase>& cases() {
  static const std::vector<FixtureCase> c = {
      {"frame-motive-1.5.0-", {2, 5, 0, 0}, 92881, "Rigid Body 1", 2},
      {"frame-motive-1.7.2-", {2, 7, 0, 0}, 411213, "Rigid Body 1", 2},
      {"frame-motive-1.9.0-", {2, 9, 0, 0}, 11823217, "Triangle", 0},
  };
  return c;
}

TEST(NatNetVersion, ParsesAndCompares) {
  EXPECT_EQ(Version::parse("4.1"), (Version{4, 1, 0, 0}));
  EXPECT_EQ(Version::parse("2.9.0.0"), (Version{2, 9, 0, 0}));
  EXPECT_EQ(Version::parse("3.1.2"), (Version{3, 1, 2, 0}));
  EXPECT_FALSE(Version::parse("4"));
  EXPECT_FALSE(Version::parse("4.1.0.0.0"));
  EXPECT_FALSE(Version::parse("4.256"));
  EXPECT_FALSE(Version::parse("4.x"));
  EXPECT_FALSE(Version::parse("4..1"));
  EXPECT_FALSE(Version::parse(""));
  EXPECT_LT((Version{2, 9, 0, 0}), (Version{2, 11, 0, 0}));
  EXPECT_TRUE((Version{4, 2, 0, 0}).at_least(4, 1));
  EXPECT_FALSE((Version{3, 1, 0, 0}).at_least(4, 0));
  EXPECT_TRUE((Version{2, 5, 0, 0}).supported());
  EXPECT_FALSE((Version{2, 4, 0, 0}).supported());
  EXPECT_FALSE((Version{5, 0, 0, 0}).supported());
  EXPECT_EQ((Version{4, 1, 0, 0}).to_string(), "4.1.0.0");
}

TEST(NatNetFixtures, ServerInfoDecodesAsTheReadmeStates) {
  for (const auto& fc : cases()) {
    const auto d = fixture(fc.prefix + "000.bin");
    auto h = decode_header(d);
    ASSERT_TRUE(h) << h.error().message();
    EXPECT_EQ(h->id(), MessageId::server_info);
    EXPECT_EQ(h->payload_bytes, 264);
    auto s = decode_server_info(d);  // strict: no byte left over
    ASSERT_TRUE(s) << fc.prefix << ": " << s.error().message();
    EXPECT_EQ(s->app_name, "NatNetLib");
    const std::array<std::uint8_t, 4> v{fc.version.major, fc.version.minor, 0, 0};
    EXPECT_EQ(s->app_version, v);
    EXPECT_EQ(s->natnet_version, fc.version);
    EXPECT_FALSE(s->has_connection_info);
  }
}

TEST(NatNetFixtures, FramesDecodeAsTheReadmeStatesWithNoByteLeftOver) {
  for (const auto& fc : cases()) {
    for (int i = 0; i < 2; ++i) {
      SCOPED_TRACE(fc.prefix + std::to_string(i + 1));
      const auto d = fixture(fc.prefix + "00" + std::to_string(i + 1) + ".bin");
      auto f = decode_frame(d, fc.version, DecodeOptions{.strict = true});
      ASSERT_TRUE(f) << f.error().message();
      EXPECT_EQ(f->frame_number, fc.first_frame + i);
      ASSERT_EQ(f->marker_sets.size(), 2U);
      EXPECT_NE(marker_set(*f, "all"), nullptr);
      EXPECT_NE(marker_set(*f, fc.second_marker_set), nullptr);
      EXPECT_EQ(f->legacy_markers.size(), fc.legacy_markers);
      ASSERT_EQ(f->rigid_bodies.size(), 1U);
      const RigidBody& rb = f->rigid_bodies[0];
      ASSERT_EQ(rb.markers.size(), 3U);
      EXPECT_EQ(rb.markers[0].id, 1);
      EXPECT_EQ(rb.markers[1].id, 2);
      EXPECT_EQ(rb.markers[2].id, 3);
      EXPECT_EQ(f->labeled_markers.size(), 3U);
      EXPECT_TRUE(f->skeletons.empty());
      EXPECT_TRUE(f->force_plates.empty());
      EXPECT_TRUE(f->devices.empty());
      if (fc.version.minor == 5) {
        EXPECT_EQ(f->suffix.timestamp, 0.0);  // 2.5: no timestamp, no params
        EXPECT_EQ(f->suffix.params, 0);
      } else {
        EXPECT_GT(f->suffix.timestamp, 1.0);  // a double, seconds since the server started
      }
      // The unit quaternion of a tracked body, and its tracking flag from 2.6 on.
      const Quatf& q = rb.orientation;
      EXPECT_NEAR(q.qx * q.qx + q.qy * q.qy + q.qz * q.qz + q.qw * q.qw, 1.0, 1e-3);
      if (fc.version.minor >= 6) {
        EXPECT_TRUE(rb.tracking_valid());
      }
      // The same through the allocation-free path.
      auto info = scan_frame(d, fc.version);
      ASSERT_TRUE(info) << info.error().message();
      EXPECT_EQ(info->frame_number, f->frame_number);
      EXPECT_EQ(info->rigid_bodies, 1U);
      EXPECT_EQ(info->labeled_markers, 3U);
      EXPECT_EQ(info->force_plates, 0U);
      int seen = 0;
      for_each_rigid_body(d, *info, [&](const RigidBodyView& v) {
        ++seen;
        EXPECT_EQ(v.id, rb.id);
        EXPECT_EQ(v.position, rb.position);
        EXPECT_EQ(v.marker_ids.size(), 3U);
      });
      EXPECT_EQ(seen, 1);
    }
  }
}

TEST(NatNetFixtures, FirstMarkerPositionsMatchTheReadme) {
  auto f15 = decode_frame(fixture("frame-motive-1.5.0-001.bin"), {2, 5, 0, 0});
  ASSERT_TRUE(f15);
  ASSERT_NE(marker_set(*f15, "Rigid Body 1"), nullptr);
  const Vec3f a = marker_set(*f15, "Rigid Body 1")->markers.at(0);
  EXPECT_NEAR(a.x, -0.30157, 1e-5);
  EXPECT_NEAR(a.y, 0.08478, 1e-5);
  EXPECT_NEAR(a.z, 1.11433, 1e-5);
  auto f19 = decode_frame(fixture("frame-motive-1.9.0-001.bin"), {2, 9, 0, 0});
  ASSERT_TRUE(f19);
  ASSERT_NE(marker_set(*f19, "Triangle"), nullptr);
  const Vec3f b = marker_set(*f19, "Triangle")->markers.at(0);
  EXPECT_NEAR(b.x, 0.34421, 1e-5);
  EXPECT_NEAR(b.y, 0.01513, 1e-5);
  EXPECT_NEAR(b.z, 0.15054, 1e-5);
  // The 1.9 labeled markers carry flags: point-cloud solved and has-model.
  EXPECT_EQ(f19->labeled_markers[0].params,
            marker_flags::point_cloud_solved | marker_flags::has_model);
}

TEST(NatNetFixtures, TheWrongVersionIsRejectedNotMisread) {
  // Each fixture under its neighbours' layouts: strict mode notices the bytes do not add up.
  const auto d25 = fixture("frame-motive-1.5.0-001.bin");
  const auto d27 = fixture("frame-motive-1.7.2-001.bin");
  const auto d29 = fixture("frame-motive-1.9.0-001.bin");
  EXPECT_FALSE(decode_frame(d25, {2, 6, 0, 0}));
  EXPECT_FALSE(decode_frame(d27, {2, 5, 0, 0}));
  EXPECT_FALSE(decode_frame(d27, {2, 9, 0, 0}));
  EXPECT_FALSE(decode_frame(d29, {2, 7, 0, 0}));
  EXPECT_FALSE(decode_frame(d29, {3, 0, 0, 0}));
  EXPECT_FALSE(decode_frame(d29, {4, 1, 0, 0}));
}

// Every prefix of every fixture is rejected with an error inside the prefix: as received
// (the header then claims more than the datagram has) and with the header made to agree.
TEST(NatNetMalformed, TruncatedAtEveryByteOffsetIsRejected) {
  for (const auto& fc : cases()) {
    for (const char* n : {"000.bin", "001.bin", "002.bin"}) {
      const auto full = fixture(fc.prefix + n);
      for (std::size_t len = 0; len < full.size(); ++len) {
        std::vector<std::uint8_t> cut(full.begin(),
                                      full.begin() + static_cast<std::ptrdiff_t>(len));
        const bool info = std::string(n) == "000.bin";
        auto decode = [&](const std::vector<std::uint8_t>& d) -> std::optional<ParseError> {
          if (info) {
            auto r = decode_server_info(d);
            return r ? std::nullopt : std::optional(r.error());
          }
          auto r = decode_frame(d, fc.version);
          return r ? std::nullopt : std::optional(r.error());
        };
        auto e = decode(cut);
        ASSERT_TRUE(e) << fc.prefix << n << " cut at " << len;
        EXPECT_LE(e->offset, len);
        if (len >= 4) {
          EXPECT_EQ(e->kind, ErrorKind::bad_header);
          test::fix_header(cut);
          auto e2 = decode(cut);
          ASSERT_TRUE(e2) << fc.prefix << n << " cut at " << len << " with header fixed";
          EXPECT_LE(e2->offset, len);
          EXPECT_NE(e2->kind, ErrorKind::trailing_bytes);
          // Lenient mode does not make a short packet acceptable either.
          if (!info) {
            EXPECT_FALSE(decode_frame(cut, fc.version, DecodeOptions{.strict = false}));
          }
        }
      }
    }
  }
}

TEST(NatNetMalformed, ExtendedPacketsAreRejectedInStrictModeOnly) {
  const auto d = fixture("frame-motive-1.9.0-001.bin");
  const Version v{2, 9, 0, 0};
  // Bytes after the end of the datagram the header describes.
  auto longer = d;
  longer.push_back(0xAB);
  auto e = decode_frame(longer, v);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::trailing_bytes);
  EXPECT_EQ(e.error().offset, d.size());
  ASSERT_TRUE(decode_frame(longer, v, DecodeOptions{.strict = false}));
  // Bytes after the end-of-data tag, inside the payload.
  auto padded = d;
  padded.insert(padded.end(), {1, 2, 3});
  test::fix_header(padded);
  e = decode_frame(padded, v);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::trailing_bytes);
  EXPECT_EQ(e.error().offset, d.size());
  EXPECT_EQ(e.error().detail, 3);
  auto lenient = decode_frame(padded, v, DecodeOptions{.strict = false});
  ASSERT_TRUE(lenient);
  EXPECT_EQ(*lenient, *decode_frame(d, v));
  // SERVERINFO with a byte too many.
  auto info = fixture("frame-motive-1.9.0-000.bin");
  info.push_back(0);
  test::fix_header(info);
  EXPECT_EQ(decode_server_info(info).error().kind, ErrorKind::trailing_bytes);
}

TEST(NatNetMalformed, ErrorsNameTheFieldAndTheByteOffset) {
  const Version v{3, 0, 0, 0};
  std::vector<std::uint8_t> d;
  {
    // 2.9, one rigid body with two markers: header 4, frame 4, marker set count 4, legacy
    // count 4, rigid body count 4; the body at 20: id, position 24, orientation 36, marker
    // count 52, positions 56, ids 80, sizes 88, mean error 96, params 100.
    const Version v29{2, 9, 0, 0};
    FrameOfData f;
    RigidBody rb;
    rb.markers = {{{1, 2, 3}, 1, 0.01F}, {{4, 5, 6}, 2, 0.01F}};
    f.rigid_bodies.push_back(rb);
    ASSERT_EQ(encode_frame(f, v29, d), EncodeStatus::ok);
    std::vector<std::uint8_t> cut(d.begin(), d.begin() + 98);
    test::fix_header(cut);
    auto e = decode_frame(cut, v29);
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().kind, ErrorKind::truncated);
    EXPECT_STREQ(e.error().field, "rigid_body.mean_error");
    EXPECT_EQ(e.error().index, 0);
    EXPECT_EQ(e.error().offset, 96U);
    EXPECT_EQ(e.error().message(),
              "truncated at rigid_body.mean_error[0], byte offset 96 (needs 4 bytes)");
  }
  // 3.0 rigid bodies are 38 bytes each: a count that needs more bytes than are left is
  // rejected at the count, before any body is read.
  FrameOfData one;
  one.rigid_bodies.push_back(RigidBody{});
  ASSERT_EQ(encode_frame(one, v, d), EncodeStatus::ok);
  test::put_i32(d, 16, 100);
  auto e = decode_frame(d, v);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::bad_count);
  EXPECT_STREQ(e.error().field, "frame.rigid_body_count");
  EXPECT_EQ(e.error().offset, 16U);
  EXPECT_EQ(e.error().detail, 100);
  // Two bodies where there is one: the second eats the suffix and the frame ends short.
  test::put_i32(d, 16, 2);
  EXPECT_EQ(decode_frame(d, v).error().kind, ErrorKind::truncated);

  // A marker count far larger than the packet.
  FrameOfData g;
  g.marker_sets = {{"a", {{1, 2, 3}}}};
  ASSERT_EQ(encode_frame(g, v, d), EncodeStatus::ok);
  test::put_i32(d, 14, 1000);  // header 4 + frame 4 + count 4 + "a\0" 2
  e = decode_frame(d, v);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::bad_count);
  EXPECT_STREQ(e.error().field, "marker_set.marker_count");
  EXPECT_EQ(e.error().offset, 14U);
  EXPECT_EQ(e.error().detail, 1000);
  test::put_i32(d, 14, -1);
  EXPECT_EQ(decode_frame(d, v).error().kind, ErrorKind::bad_count);

  // An unterminated string.
  std::vector<std::uint8_t> s = {7, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 'a', 'b', 'c', 'd', 'e', 'f'};
  test::fix_header(s);
  e = decode_frame(s, v);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::unterminated_string);
  EXPECT_STREQ(e.error().field, "marker_set.name");
  EXPECT_EQ(e.error().offset, 12U);
}

TEST(NatNetMalformed, HeaderWrongMessageAndVersionAreRejected) {
  const auto info = fixture("frame-motive-1.9.0-000.bin");
  EXPECT_EQ(decode_frame(info, {2, 9, 0, 0}).error().kind, ErrorKind::wrong_message);
  EXPECT_EQ(decode_model_def(info, {2, 9, 0, 0}).error().kind, ErrorKind::wrong_message);
  const auto frame = fixture("frame-motive-1.9.0-001.bin");
  EXPECT_EQ(decode_frame(frame, {2, 4, 0, 0}).error().kind, ErrorKind::unsupported_version);
  EXPECT_EQ(decode_frame(frame, {5, 0, 0, 0}).error().kind, ErrorKind::unsupported_version);
  const std::vector<std::uint8_t> tiny = {7, 0};
  EXPECT_EQ(decode_header(tiny).error().kind, ErrorKind::truncated);
  const std::vector<std::uint8_t> empty;
  EXPECT_FALSE(decode_header(empty));
  EXPECT_FALSE(decode_frame(empty, {3, 0, 0, 0}));
}

TEST(NatNetMalformed, SectionSizesMustAgreeWithTheirContentIn41) {
  const Version v{4, 1, 0, 0};
  FrameOfData f;
  f.rigid_bodies.push_back(RigidBody{});
  std::vector<std::uint8_t> d;
  ASSERT_EQ(encode_frame(f, v, d), EncodeStatus::ok);
  // header 4, frame 4, marker sets count+size 8, legacy count+size 8, rigid body count 4,
  // rigid body section size at 28 (= 38), the body at 32.
  std::int32_t size = 0;
  std::memcpy(&size, d.data() + 28, 4);
  ASSERT_EQ(size, 38);
  // A section that says it is larger than its content, with the bytes to back it: strict
  // rejects it, lenient skips to the stated end (room for fields a later minor adds).
  auto bigger = d;
  bigger.insert(bigger.begin() + 32 + 38, {0xEE, 0xEE});
  test::put_i32(bigger, 28, 40);
  test::fix_header(bigger);
  auto e = decode_frame(bigger, v);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::bad_section_size);
  EXPECT_STREQ(e.error().field, "frame.rigid_bodies_size");
  EXPECT_EQ(e.error().offset, 28U);
  auto lenient = decode_frame(bigger, v, DecodeOptions{.strict = false});
  ASSERT_TRUE(lenient) << lenient.error().message();
  EXPECT_EQ(lenient->rigid_bodies.size(), 1U);
  // A section smaller than its content cannot be read past, in either mode.
  auto smaller = d;
  test::put_i32(smaller, 28, 30);
  EXPECT_FALSE(decode_frame(smaller, v, DecodeOptions{.strict = false}));
  test::put_i32(smaller, 28, 100000);
  EXPECT_EQ(decode_frame(smaller, v).error().kind, ErrorKind::bad_section_size);
}

TEST(NatNetModelDef, UnknownDatasetIsSkippedBySizeIn41) {
  const Version v{4, 1, 0, 0};
  ModelDef def;
  RigidBodyDescription rb;
  rb.name = "quad";
  rb.id = 3;
  def.datasets.emplace_back(rb);
  def.datasets.emplace_back(UnknownDataset{42, 10, 0});
  rb.name = "other";
  rb.id = 4;
  def.datasets.emplace_back(rb);
  std::vector<std::uint8_t> d;
  ASSERT_EQ(encode_model_def(def, v, d), EncodeStatus::ok);
  auto got = decode_model_def(d, v);
  ASSERT_TRUE(got) << got.error().message();
  ASSERT_EQ(got->datasets.size(), 3U);
  const auto* unknown = std::get_if<UnknownDataset>(&got->datasets[1]);
  ASSERT_NE(unknown, nullptr);
  EXPECT_EQ(unknown->type, 42);
  EXPECT_EQ(unknown->size, 10U);
  ASSERT_NE(got->rigid_body("other"), nullptr);
  EXPECT_EQ(got->rigid_body("other")->id, 4);
  EXPECT_EQ(got->rigid_body(3)->name, "quad");
}

TEST(NatNetModelDef, UnknownDatasetIsRejectedCleanlyBefore41) {
  for (const Version v : {Version{2, 9, 0, 0}, Version{3, 0, 0, 0}, Version{4, 0, 0, 0}}) {
    // count 2: a rigid body description, then type 42 with whatever follows.
    ModelDef def;
    RigidBodyDescription rb;
    rb.name = "quad";
    def.datasets.emplace_back(rb);
    std::vector<std::uint8_t> d;
    ASSERT_EQ(encode_model_def(def, v, d), EncodeStatus::ok);
    test::put_i32(d, 4, 2);
    const std::size_t type_at = d.size();
    d.insert(d.end(), {42, 0, 0, 0, 1, 2, 3, 4, 5, 6});
    test::fix_header(d);
    auto e = decode_model_def(d, v);
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().kind, ErrorKind::unknown_dataset);
    EXPECT_STREQ(e.error().field, "dataset.type");
    EXPECT_EQ(e.error().index, 1);
    EXPECT_EQ(e.error().offset, type_at);
    EXPECT_EQ(e.error().detail, 42);
  }
  // Force plate descriptions do not exist before 3.0: rejected, not guessed at.
  std::vector<std::uint8_t> fp = {5, 0, 0, 0, 1, 0, 0, 0, 3, 0, 0, 0};
  test::fix_header(fp);
  EXPECT_EQ(decode_model_def(fp, {2, 9, 0, 0}).error().kind, ErrorKind::unknown_dataset);
}

TEST(NatNetModelDef, DatasetSizeMustAgreeIn41) {
  const Version v{4, 1, 0, 0};
  ModelDef def;
  def.datasets.emplace_back(CameraDescription{"cam", {1, 2, 3}, {0, 0, 0, 1}});
  std::vector<std::uint8_t> d;
  ASSERT_EQ(encode_model_def(def, v, d), EncodeStatus::ok);
  // header 4, count 4, type 4, size at 12.
  auto bigger = d;
  bigger.push_back(0);
  test::put_i32(bigger, 12, static_cast<std::int32_t>(d.size() - 16 + 1));
  test::fix_header(bigger);
  EXPECT_EQ(decode_model_def(bigger, v).error().kind, ErrorKind::bad_section_size);
  EXPECT_TRUE(decode_model_def(bigger, v, DecodeOptions{.strict = false}));
  auto huge = d;
  test::put_i32(huge, 12, 1 << 30);
  EXPECT_EQ(decode_model_def(huge, v).error().kind, ErrorKind::bad_section_size);
}

// Random bytes and bit-flipped fixtures: every outcome is a value, never a crash (ASan/UBSan
// builds check the "never reads outside" part).
TEST(NatNetMalformed, GarbageNeverCrashes) {
  std::mt19937 rng(12345);
  const std::vector<Version> versions = {{2, 5, 0, 0},  {2, 7, 0, 0}, {2, 9, 0, 0},
                                         {2, 11, 0, 0}, {3, 0, 0, 0}, {3, 1, 0, 0},
                                         {4, 0, 0, 0},  {4, 1, 0, 0}, {4, 2, 0, 0}};
  std::vector<std::vector<std::uint8_t>> seeds;
  for (const auto& fc : cases()) {
    seeds.push_back(fixture(fc.prefix + "001.bin"));
  }
  std::vector<std::uint8_t> rich;
  for (const Version& v : versions) {
    ASSERT_EQ(encode_frame(test::rich_frame(), v, rich), EncodeStatus::ok);
    seeds.push_back(rich);
    ASSERT_EQ(encode_model_def(test::rich_model_def(), v, rich), EncodeStatus::ok);
    seeds.push_back(rich);
  }
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    std::vector<std::uint8_t> d;
    if (i % 2 == 0) {
      d.resize(rng() % 400);
      for (auto& b : d) {
        b = static_cast<std::uint8_t>(rng());
      }
      if (d.size() >= 4) {
        d[0] = static_cast<std::uint8_t>(i % 3 == 0 ? 5 : 7);
        d[1] = 0;
        test::fix_header(d);
      }
    } else {
      d = seeds[rng() % seeds.size()];
      for (int flips = 1 + static_cast<int>(rng() % 4); flips > 0; --flips) {
        d[rng() % d.size()] ^= static_cast<std::uint8_t>(1U << (rng() % 8));
      }
    }
    const Version v = versions[rng() % versions.size()];
    const DecodeOptions o{.strict = (i % 3) != 0};
    accepted += decode_frame(d, v, o).has_value() ? 1 : 0;
    accepted += scan_frame(d, v, o).has_value() ? 1 : 0;
    accepted += decode_model_def(d, v, o).has_value() ? 1 : 0;
    accepted += decode_server_info(d, o).has_value() ? 1 : 0;
  }
  SUCCEED() << accepted << " inputs accepted";
}

}  // namespace
}  // namespace hoverlink::natnet
