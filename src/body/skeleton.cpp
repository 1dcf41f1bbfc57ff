#include "body/skeleton.h"

#include <cmath>

#include "body/body_tables.h"
#include "body/generated/body_tables_data.h"

namespace psp::body {

const std::array<int, kNumJoints> kParents = {-1, 0, 0, 0,  1,  2,  3,  4,  5,  6,  7,  8,
                                              9,  9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

const std::array<const char*, kNumJoints> kJointNames = {
    "Pelvis",     "L_Hip",      "R_Hip",   "Spine1",  "L_Knee",  "R_Knee",   "Spine2",   "L_Ankle",
    "R_Ankle",    "Spine3",     "L_Foot",  "R_Foot",  "Neck",    "L_Collar", "R_Collar", "Head",
    "L_Shoulder", "R_Shoulder", "L_Elbow", "R_Elbow", "L_Wrist", "R_Wrist",  "L_Hand",   "R_Hand"};

int joint_index(std::string_view name) {
  for (int j = 0; j < kNumJoints; ++j)
    if (name == kJointNames[j]) return j;
  return -1;
}

int mirror_joint(int j) {
  static const std::array<int, kNumJoints> m = {0,  2,  1,  3,  5,  4,  6,  8,  7,  9,  11, 10,
                                                12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};
  return m[j];
}

std::array<Vec3, kNumJoints> BodyShape::rest_positions() const {
  std::array<Vec3, kNumJoints> p;
  p[0] = offsets[0];
  for (int j = 1; j < kNumJoints; ++j) p[j] = p[kParents[j]] + offsets[j];
  return p;
}

bool BodyShape::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "body '" + name + "': " + m;
    return false;
  };
  for (int j = 0; j < kNumJoints; ++j)
    if (!offsets[j].allFinite())
      return fail(std::string("offset of ") + kJointNames[j] + " is not finite");
  for (int j = 1; j < kNumJoints; ++j)
    if (offsets[j].norm() < 1e-4)
      return fail(std::string("bone to ") + kJointNames[j] + " has zero length");
  if (!(height > 0.2 && height < 3.0))
    return fail("height " + std::to_string(height) + " m outside (0.2, 3)");
  if (!(offsets[0].y() > 0)) return fail("pelvis must be above the floor");
  return true;
}

BoneLengths bone_lengths(const BodyShape& shape) {
  BoneLengths b;
  for (int j = 1; j < kNumJoints; ++j) b[j - 1] = shape.offsets[j].norm();
  return b;
}

const BodyShape& template_body() {
  // the MPFB2 template once the tables are generated; the SMPL reference before that
  static const BodyShape shape =
      generated::kNumAges > 0 ? embedded_tables().template_body.shape : smpl_reference_body();
  return shape;
}

const BodyShape& smpl_reference_body() {
  static const BodyShape shape = [] {
    BodyShape s;
    s.name = "smpl-male-reference";
    // joint offsets from the parent: digest 5.2 (carticulate SMPL_male.armature "bone" field)
    const double o[kNumJoints][3] = {{0, 0, 0},
                                     {0.0586, -0.0823, -0.0177},
                                     {-0.0603, -0.0905, -0.0135},
                                     {0.0044, 0.1244, -0.0384},
                                     {0.0435, -0.3865, 0.0080},
                                     {-0.0433, -0.3837, -0.0048},
                                     {0.0045, 0.1380, 0.0268},
                                     {-0.0148, -0.4269, -0.0374},
                                     {0.0191, -0.4200, -0.0346},
                                     {-0.0023, 0.0560, 0.0029},
                                     {0.0411, -0.0603, 0.1220},
                                     {-0.0348, -0.0621, 0.1303},
                                     {-0.0134, 0.2116, -0.0335},
                                     {0.0717, 0.1140, -0.0189},
                                     {-0.0830, 0.1125, -0.0237},
                                     {0.0101, 0.0889, 0.0504},
                                     {0.1229, 0.0452, -0.0190},
                                     {-0.1132, 0.0469, -0.0085},
                                     {0.2553, -0.0156, -0.0229},
                                     {-0.2601, -0.0144, -0.0313},
                                     {0.2657, 0.0127, -0.0074},
                                     {-0.2691, 0.0068, -0.0060},
                                     {0.0867, -0.0106, -0.0156},
                                     {-0.0888, -0.0087, -0.0101}};
    for (int j = 0; j < kNumJoints; ++j) s.offsets[j] = Vec3(o[j][0], o[j][1], o[j][2]);
    // [derived, interim] the sole 2.4 cm below the lower foot joint (y -0.9564 from the pelvis)
    // puts the pelvis 0.98 m above the floor; the heel 5 cm behind the ankle on the sole.
    const double pelvis_y = 0.98;
    s.offsets[0] = Vec3(0, pelvis_y, 0);
    const auto rest = s.rest_positions();
    for (int side = 0; side < 2; ++side) {
      const int ankle = side == 0 ? kLAnkle : kRAnkle, foot = side == 0 ? kLFoot : kRFoot;
      s.feet[side].heel_j = Vec3(0, -rest[ankle].y(), -0.05);
      s.feet[side].toe_j = Vec3(0, -rest[foot].y(), 0.0);
    }
    // [derived, interim] head top 0.18 m above the Head joint: stature ~1.78 m (digest 5.2 gives
    // no mesh height; the body-model issue measures it on the mesh)
    s.head_top = 0.18;
    s.height = rest[kHead].y() + s.head_top;
    return s;
  }();
  return shape;
}

BodyShape scale_to_height(const BodyShape& shape, double height_m) {
  const double k = height_m / shape.height;  // paper Eq. 1
  BodyShape s = shape;
  s.name = shape.name + "@" + std::to_string(int(std::lround(height_m * 100))) + "cm";
  for (auto& o : s.offsets) o *= k;
  for (auto& f : s.feet) {
    f.heel_j *= k;
    f.toe_j *= k;
  }
  s.head_top *= k;
  s.height = height_m;
  return s;
}

double leg_length(const BodyShape& s) {
  const double l = s.offsets[kLKnee].norm() + s.offsets[kLAnkle].norm() - s.feet[0].heel_j.y();
  const double r = s.offsets[kRKnee].norm() + s.offsets[kRAnkle].norm() - s.feet[1].heel_j.y();
  return 0.5 * (l + r);
}

}  // namespace psp::body
