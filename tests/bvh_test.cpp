#include "io/bvh.h"

#include <gtest/gtest.h>

#include "body/kinematics.h"
#include "core/error.h"
#include "retarget/motion_file.h"
#include "test_util.h"

namespace psp::io {
using namespace psp::retarget;  // these tests read files and retarget them
namespace {

// mixed channel orders, an End Site, centimetres, CRLF on one line, a tab
const char* kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n{\n  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
    "  JOINT Chest\n  {\n    OFFSET 0 20 0\n    CHANNELS 3 Xrotation Zrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 50 0\n    }\n  }\n"
    "  JOINT Leg\n  {\n    OFFSET 10 -5 0\r\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT Shin\n    {\n      OFFSET 0 -40 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      End Site\n      {\n        OFFSET 0 -45 0\n      }\n    }\n  }\n}\n"
    "MOTION\nFrames: 2\nFrame Time:\t0.0333333\n"
    "1 90 2  10 20 30  5 6 7  -10 0 0  45 0 0\n"
    "2 91 3  0 0 0  0 0 0  0 0 0  0 0 0\n";

TEST(Bvh, ParsesHierarchyChannelsAndUnits) {
  const SourceMotion m = read_bvh(TextFile::from_string("small.bvh", kSmall));
  ASSERT_EQ(m.skeleton.size(), 4);
  EXPECT_EQ(m.skeleton.names[2], "Leg");
  EXPECT_EQ(m.skeleton.parents[3], 2);
  EXPECT_NEAR(m.fps, 30.0, 1e-3);
  ASSERT_EQ(m.n_frames, 2);
  // cm detected: offsets in metres
  EXPECT_LT((m.skeleton.offsets[2] - Vec3(0.1, -0.05, 0)).norm(), 1e-12);
  EXPECT_LT((m.skeleton.end_sites[1] - Vec3(0, 0.5, 0)).norm(), 1e-12);
  // root position replaces the zero offset
  EXPECT_LT((m.translations(0)[0] - Vec3(0.01, 0.9, 0.02)).norm(), 1e-12);
  const double d = M_PI / 180;
  // root: Y X Z order, intrinsic
  const Mat3 root = axis_rotation(1, 10 * d) * axis_rotation(0, 20 * d) * axis_rotation(2, 30 * d);
  EXPECT_LT((m.rotations(0)[0] - root).norm(), 1e-12);
  const Mat3 chest = axis_rotation(0, 5 * d) * axis_rotation(2, 6 * d) * axis_rotation(1, 7 * d);
  EXPECT_LT((m.rotations(0)[1] - chest).norm(), 1e-12);
  EXPECT_LT((m.rotations(1)[3] - Mat3::Identity()).norm(), 1e-12);
}

TEST(Bvh, FrameTimeOverrideAndExplicitUnit) {
  BvhReadParams p;
  p.fps_override = 120;
  p.unit = LengthUnit::kMetre;  // read the numbers as metres
  const SourceMotion m = read_bvh(TextFile::from_string("small.bvh", kSmall), p);
  EXPECT_EQ(m.fps, 120);
  EXPECT_NEAR(m.skeleton.offsets[1].y(), 20.0, 1e-12);
}

TEST(Bvh, WriteReadRoundTripIsExact) {
  std::mt19937 rng(21);
  const body::BodyShape shape = body::scale_to_height(body::template_body(), 1.23);
  const body::Motion m = test::random_motion(rng, 40, 60, shape, 1.5);
  for (const char* order : {"ZXY", "XYZ", "YZX"}) {
    BvhWriteParams wp;
    wp.rotation_order = order;
    wp.precision = 10;
    const std::string text = write_bvh(m, wp);
    MotionLoadParams lp;
    const SourceMotion src = read_bvh(TextFile::from_string("rt.bvh", text));
    ASSERT_TRUE(is_psp_skeleton(src.skeleton));
    ASSERT_EQ(src.n_frames, m.n_frames());
    EXPECT_NEAR(src.fps, 60.0, 1e-6);
    std::array<int, body::kNumJoints> idx;  // the file lists joints depth first
    for (int j = 0; j < body::kNumJoints; ++j)
      idx[size_t(j)] = src.skeleton.find(body::kJointNames[size_t(j)]);
    for (int f = 0; f < m.n_frames(); ++f) {
      for (int j = 0; j < body::kNumJoints; ++j)
        ASSERT_LT(geodesic_angle(src.rotations(f)[idx[size_t(j)]], m.frame(f)[j]), 1e-8)
            << order << " " << j;
      ASSERT_LT((src.translations(f)[0] - m.root_w[size_t(f)]).norm(), 1e-9);
    }
    for (int j = 1; j < body::kNumJoints; ++j)
      ASSERT_LT((src.skeleton.offsets[size_t(idx[size_t(j)])] - shape.offsets[size_t(j)]).norm(),
                1e-9);
  }
}

TEST(Bvh, OwnFileLoadsBackWithItsBodyShape) {
  std::mt19937 rng(22);
  const body::BodyShape shape = body::scale_to_height(body::template_body(), 1.1);
  const body::Motion m = test::random_motion(rng, 30, 60, shape);
  const std::string path = ::testing::TempDir() + "/own.bvh";
  write_bvh_file(path, m);
  const body::Motion back = load_motion(path);
  ASSERT_EQ(back.n_frames(), m.n_frames());
  EXPECT_NEAR(back.shape.height, 1.1, 1e-6);
  EXPECT_NEAR(back.shape.offsets[0].y(), shape.offsets[0].y(), 1e-6);
  for (int f = 0; f < m.n_frames(); ++f)
    for (int j = 0; j < body::kNumJoints; ++j)
      ASSERT_LT(geodesic_angle(back.frame(f)[j], m.frame(f)[j]), 1e-6);
}

TEST(Bvh, ErrorsNameFileLineAndField) {
  std::string bad = kSmall;
  bad.replace(bad.find("45 0 0"), 6, "45 zz 0");
  try {
    read_bvh(TextFile::from_string("bad.bvh", bad));
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 33);
    EXPECT_NE(std::string(e.what()).find("bad.bvh:33"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'zz'"), std::string::npos) << e.what();
  }
  std::string short_line = kSmall;
  short_line.replace(short_line.find("45 0 0"), 6, "45 0");
  EXPECT_THROW(read_bvh(TextFile::from_string("short.bvh", short_line)), ParseError);
  EXPECT_THROW(read_bvh(TextFile::from_string("empty.bvh", "")), ParseError);
}

}  // namespace
}  // namespace psp::io
