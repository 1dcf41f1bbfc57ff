// CDC 2000 growth charts (../shared/data/anthropometry/cdc-growth-2000): stature and weight by
// sex, age and percentile, from the LMS tables (public domain).
#pragma once

#include <string>
#include <vector>

namespace psp::body {

struct LmsRow {
  double age_months, L, M, S;
};

/// The four CDC tables: stature 2-20 y, recumbent length 0-36 months, weight 2-20 y, weight 0-36
/// months; rows per sex (0 male, 1 female; CDC codes 1 and 2).
struct GrowthTables {
  std::vector<LmsRow> stature[2], length_inf[2], weight[2], weight_inf[2];
  /// Loads from the cdc-growth-2000 folder; throws psp::Error naming file and line.
  static GrowthTables load(const std::string& dir);

  /// Stature (cm) at a percentile (0..100) for sex 'm'/'f' and age in years; lengths below 2 y,
  /// the 20-year value above 20 y.
  double stature_cm(char sex, double age_years, double percentile = 50) const;
  /// Weight (kg) likewise.
  double weight_kg(char sex, double age_years, double percentile = 50) const;
};

/// The LMS value at z: M (1 + L S z)^(1/L) (M exp(S z) when L = 0).
double lms_value(const LmsRow& r, double z);
/// The standard-normal quantile for a percentile in (0, 100).
double normal_quantile(double percentile);

}  // namespace psp::body
