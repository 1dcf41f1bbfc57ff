// The embedded default body data: compact tables generated from MPFB2 by `psp body-tables`
// (src/body/generated/body_tables.cpp), so that PSP needs no ../shared at run time.
//
// - the template body: one fixed adult (male, 30 y, 176.8 cm = CDC P50 stature at 20 y, MakeHuman
//   average muscle and weight), its segment masses / centres of mass / inertias and IMU sites;
// - a shape space: for each sex and age knot, the 24 joint offsets (and feet, head top, mass) at
//   CDC P50 stature and their derivative with respect to stature (from P5 and P95 bodies); a body
//   of any age, sex and height is the linear interpolation in age plus the height term.
#pragma once

#include <array>
#include <vector>

#include "body/imu_sites.h"
#include "body/mass_properties.h"
#include "body/skeleton.h"

namespace psp::body {

/// Everything about one body that the tables keep, as a flat vector (see pack / unpack).
struct ShapeSample {
  BodyShape shape;
  std::array<double, kNumJoints> segment_mass{};  // kg
  double mass = 0;                                // kg
  std::array<Vec3, kImus> imu_offsets{};          // IMU site - its joint, joint frame (rest), m
};

/// Doubles per packed sample: offsets (72), feet (12), head top, height, masses (24), mass, IMU
/// (18).
constexpr int kPackedSize = 72 + 12 + 2 + 24 + 1 + 18;
std::array<double, kPackedSize> pack(const ShapeSample& s);
ShapeSample unpack(const double* v, const std::string& name);

struct BodyTables {
  ShapeSample template_body;
  std::array<SegmentInertia, kNumJoints> template_segments{};
  std::array<int, kImus> imu_vertices{};
  std::array<Vec3, kImus> template_imu_offsets{};             // site - joint, joint frame, m
  std::vector<double> ages;                                   // age knots, years
  std::vector<double> p50_height[2];                          // [sex 0 = m, 1 = f][age] metres
  std::vector<std::array<double, kPackedSize>> at_p50[2];     // [sex][age] packed sample
  std::vector<std::array<double, kPackedSize>> per_metre[2];  // [sex][age] d(sample)/d(height)
};

/// The tables compiled into the library.
const BodyTables& embedded_tables();

/// A body of any age (1..90 y), sex ('f'/'m') and height (m; 0 = CDC P50) from the shape space.
/// Throws psp::Error on bad parameters.
ShapeSample shape_space_body(const BodyTables& t, double age_years, char sex, double height_m = 0);

/// The template body's segment inertial properties and IMU sites, scaled to a height (paper mode:
/// lengths x k, masses x k^3, inertias x k^5).
std::array<SegmentInertia, kNumJoints> template_segments_at(double height_m);

}  // namespace psp::body
