// Declarations of the generated body tables (src/body/generated/body_tables_data.cpp, written by
// `psp body-tables --out src/body/generated/body_tables_data.cpp`; do not edit that file by hand).
#pragma once

namespace psp::body::generated {

extern const int kPacked;                 // the packed sample size the tables were written with
extern const double kTemplate[];          // packed template sample (body_tables.h kPackedSize)
extern const double kTemplateSegments[];  // 24 x (mass, com xyz, Ixx Iyy Izz Ixy Ixz Iyz)
extern const int kImuVertices[];          // 6 base-mesh vertex indices
extern const double kImuOffsets[];        // 6 x 3, template site - joint, metres
extern const int kNumAges;
extern const double kAges[];              // kNumAges knots, years
extern const double kP50Height[];         // 2 x kNumAges (m, f), metres
extern const double kAtP50[];             // 2 x kNumAges x kPackedSize
extern const double kPerMetre[];          // 2 x kNumAges x kPackedSize

}  // namespace psp::body::generated
