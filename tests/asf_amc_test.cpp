#include "io/asf_amc.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace psp::io {
namespace {

// a three-bone leg in CMU units (length 0.45 -> 1 unit = 0.05644 m), CRLF, a Latin-1 comment
const char* kAsf =
    "# ASF test \xe9\xe8\r\n:version 1.10\r\n:name test\r\n:units\r\n  mass 1.0\r\n  length "
    "0.45\r\n"
    "  angle deg\r\n:documentation\r\n  anything here\r\n:root\r\n   order TX TY TZ RX RY RZ\r\n"
    "   axis XYZ\r\n   position 0 0 0\r\n   orientation 0 0 0\r\n:bonedata\r\n"
    "  begin\r\n     id 1\r\n     name lhipjoint\r\n     direction 1 0 0\r\n     length 1\r\n"
    "     axis 0 0 0  XYZ\r\n  end\r\n"
    "  begin\r\n     id 2\r\n     name lfemur\r\n     direction 0 -1 0\r\n     length 8\r\n"
    "     axis 0 0 20  XYZ\r\n    dof rx ry rz\r\n    limits (-160.0 20.0)\r\n"
    "           (-70.0 70.0)\r\n           (-60.0 70.0)\r\n  end\r\n"
    "  begin\r\n     id 3\r\n     name ltibia\r\n     direction 0 -1 0\r\n     length 7\r\n"
    "     axis 0 0 20  XYZ\r\n    dof rx\r\n    limits (-10.0 170.0)\r\n  end\r\n"
    ":hierarchy\r\n  begin\r\n    root lhipjoint\r\n    lhipjoint lfemur\r\n    lfemur ltibia\r\n  "
    "end\r\n";

const char* kAmc =
    "#!OML:ASF test\r\n:FULLY-SPECIFIED\r\n:DEGREES\r\n"
    "1\r\nroot 0 17 0 0 0 0\r\nlfemur 0 0 0\r\nltibia 0\r\n"
    "2\r\nroot 1 17 2 0 90 0\r\nlfemur -90 0 0\r\nltibia 90\r\n";

TEST(AsfAmc, SkeletonUnitsAndJointsAtBoneStarts) {
  const AsfSkeleton asf = read_asf(TextFile::from_string("t.asf", kAsf));
  const double u = 0.0254 / 0.45;
  EXPECT_NEAR(asf.metres_per_unit, u, 1e-12);
  const SourceSkeleton& s = asf.skeleton;
  ASSERT_EQ(s.size(), 4);
  EXPECT_EQ(s.names[2], "lfemur");
  EXPECT_LT(s.offsets[1].norm(), 1e-12);                           // lhipjoint starts at the root
  EXPECT_LT((s.offsets[2] - Vec3(u, 0, 0)).norm(), 1e-12);         // lfemur at lhipjoint's end
  EXPECT_LT((s.offsets[3] - Vec3(0, -8 * u, 0)).norm(), 1e-12);    // ltibia at the femur's end
  EXPECT_LT((s.end_sites[3] - Vec3(0, -7 * u, 0)).norm(), 1e-12);  // the leaf's end
}

TEST(AsfAmc, MotionFollowsAxisAndDofConventions) {
  const AsfSkeleton asf = read_asf(TextFile::from_string("t.asf", kAsf));
  const SourceMotion m = read_amc(TextFile::from_string("t.amc", kAmc), asf);
  ASSERT_EQ(m.n_frames, 2);
  EXPECT_EQ(m.fps, 120);
  const double u = 0.0254 / 0.45;
  std::vector<Mat3> R;
  std::vector<Vec3> p;
  source_fk(m, 0, R, p);
  EXPECT_LT((p[0] - Vec3(0, 17 * u, 0)).norm(), 1e-12);
  EXPECT_LT((p[3] - Vec3(u, 9 * u, 0)).norm(), 1e-12);  // straight leg hanging down
  source_fk(m, 1, R, p);
  // root turned 90 deg about y; femur rx -90 in the bone frame C = Rz(20): C Rx C^-1 lifts the
  // thigh forward (about the bone's tilted x axis); the knee rx 90 bends the shank back down
  const Mat3 Ry = axis_rotation(1, M_PI / 2);
  const Mat3 C = axis_rotation(2, 20 * M_PI / 180);
  const Mat3 Gf = Ry * C * axis_rotation(0, -M_PI / 2) * C.transpose();
  const Vec3 knee = p[2] + Gf * Vec3(0, -8 * u, 0);
  EXPECT_LT((p[3] - knee).norm(), 1e-12);
  EXPECT_LT((p[0] - Vec3(u, 17 * u, 2 * u)).norm(), 1e-12);
  const Mat3 Gt = Gf * C * axis_rotation(0, M_PI / 2) * C.transpose();
  EXPECT_LT((R[3] - Gt).norm(), 1e-12);
}

TEST(AsfAmc, ErrorsNameFileLineAndBone) {
  const AsfSkeleton asf = read_asf(TextFile::from_string("t.asf", kAsf));
  try {
    read_amc(TextFile::from_string("bad.amc", "1\nroot 0 0 0 0 0 0\nltibia 1 2\n"), asf);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.amc:3: ltibia: 2 values, expected 1"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_amc(TextFile::from_string("b.amc", "1\nrfemur 0 0 0\n"), asf), ParseError);
  EXPECT_THROW(read_amc(TextFile::from_string("b.amc", "1\nltibia nan\n"), asf), ParseError);
  EXPECT_THROW(read_amc(TextFile::from_string("b.amc", ""), asf), ParseError);
  EXPECT_THROW(read_asf(TextFile::from_string("b.asf", ":bonedata\n")), ParseError);
}

}  // namespace
}  // namespace psp::io
