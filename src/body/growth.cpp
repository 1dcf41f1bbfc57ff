#include "body/growth.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::body {

namespace {

void load_table(const std::string& path, std::vector<LmsRow> out[2]) {
  const TextFile f = TextFile::load(path);
  std::vector<std::string_view> cells;
  for (int i = 1; i < f.n_lines(); ++i) {  // line 1 is the header
    const std::string_view line = f.line(i);
    if (line.empty()) continue;
    cells.clear();
    size_t start = 0;
    while (start <= line.size()) {
      size_t c = line.find(',', start);
      if (c == std::string_view::npos) c = line.size();
      cells.push_back(line.substr(start, c - start));
      start = c + 1;
    }
    double v[5];
    bool ok = cells.size() >= 5;
    for (int k = 0; ok && k < 5; ++k) ok = parse_double(cells[size_t(k)], v[k]);
    if (!ok || (v[0] != 1 && v[0] != 2))
      throw ParseError(path, i + 1, "Sex,Agemos,L,M,S", "expected numbers");
    out[int(v[0]) - 1].push_back({v[1], v[2], v[3], v[4]});
  }
  for (int s = 0; s < 2; ++s)
    if (out[s].empty()) throw Error(path + ": no rows for sex " + std::to_string(s + 1));
}

double interp(const std::vector<LmsRow>& t, double months, double z) {
  months = std::clamp(months, t.front().age_months, t.back().age_months);
  auto it = std::lower_bound(t.begin(), t.end(), months,
                             [](const LmsRow& r, double m) { return r.age_months < m; });
  if (it == t.begin()) return lms_value(*it, z);
  const LmsRow& b = *it;
  const LmsRow& a = *(it - 1);
  const double u = (months - a.age_months) / (b.age_months - a.age_months);
  return (1 - u) * lms_value(a, z) + u * lms_value(b, z);
}

int sex_index(char sex) {
  if (sex == 'm') return 0;
  if (sex == 'f') return 1;
  throw Error(fmt::format("sex '{}' is not f or m", sex));
}

}  // namespace

double lms_value(const LmsRow& r, double z) {
  if (std::abs(r.L) < 1e-9) return r.M * std::exp(r.S * z);
  return r.M * std::pow(1 + r.L * r.S * z, 1 / r.L);
}

double normal_quantile(double p) {
  // Acklam's rational approximation, |error| < 1.2e-9
  if (!(p > 0 && p < 100)) throw Error(fmt::format("percentile {} outside (0, 100)", p));
  const double q = p / 100;
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  if (q < 0.02425) {
    const double t = std::sqrt(-2 * std::log(q));
    return (((((c[0] * t + c[1]) * t + c[2]) * t + c[3]) * t + c[4]) * t + c[5]) /
           ((((d[0] * t + d[1]) * t + d[2]) * t + d[3]) * t + 1);
  }
  if (q > 1 - 0.02425) return -normal_quantile(100 - p);
  const double r = q - 0.5, t = r * r;
  return (((((a[0] * t + a[1]) * t + a[2]) * t + a[3]) * t + a[4]) * t + a[5]) * r /
         (((((b[0] * t + b[1]) * t + b[2]) * t + b[3]) * t + b[4]) * t + 1);
}

GrowthTables GrowthTables::load(const std::string& dir) {
  GrowthTables g;
  load_table(dir + "/statage.csv", g.stature);
  load_table(dir + "/lenageinf.csv", g.length_inf);
  load_table(dir + "/wtage.csv", g.weight);
  load_table(dir + "/wtageinf.csv", g.weight_inf);
  return g;
}

double GrowthTables::stature_cm(char sex, double age_years, double percentile) const {
  const int s = sex_index(sex);
  const double months = age_years * 12, z = normal_quantile(percentile);
  return months < 24 ? interp(length_inf[s], months, z) : interp(stature[s], months, z);
}

double GrowthTables::weight_kg(char sex, double age_years, double percentile) const {
  const int s = sex_index(sex);
  const double months = age_years * 12, z = normal_quantile(percentile);
  return months < 24 ? interp(weight_inf[s], months, z) : interp(weight[s], months, z);
}

}  // namespace psp::body
