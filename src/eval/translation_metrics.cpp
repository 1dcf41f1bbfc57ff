#include "eval/translation_metrics.h"

#include "core/error.h"

namespace psp::eval {

TranslationErrors translation_errors(const std::vector<Vec3>& pred, const std::vector<Vec3>& gt) {
  if (pred.size() != gt.size())
    throw Error("translation metrics: prediction and ground truth lengths differ");
  TranslationErrors r;
  const size_t n = gt.size();
  std::vector<double> d(n, 0.0);
  for (size_t t = 1; t < n; ++t) d[t] = d[t - 1] + (gt[t] - gt[t - 1]).norm();
  r.travelled_m = n ? d[n - 1] : 0;
  double sum_per_m = 0, along = 0, across = 0;
  long all = 0, directed = 0;
  for (int w = 1; w <= 7; ++w) {
    double sum = 0;
    long pairs = 0;
    size_t e = 0, last_e = 0;
    for (size_t s = 0; s < n; ++s) {
      if (e < s) e = s;
      while (e < n && d[e] - d[s] < w) ++e;
      if (e >= n) break;
      if (pairs && e == last_e) continue;  // only the first s for each new e
      last_e = e;
      const Vec3 g = gt[e] - gt[s], p = pred[e] - pred[s];
      const double path = d[e] - d[s], err = (g - p).norm() / path * w;
      if (g.norm() > 0.1 * path) {  // a direction to split the error along
        const Vec3 u = g / g.norm();
        along += (p.dot(u) - g.norm()) / path;
        across += (p - p.dot(u) * u).norm() / path;
        ++directed;
      }
      sum += err;
      sum_per_m += err / w;
      ++pairs;
      ++all;
    }
    r.pairs[size_t(w - 1)] = pairs;
    r.error_m[size_t(w - 1)] = pairs ? sum / double(pairs) : 0.0;
  }
  r.per_metre = all ? sum_per_m / double(all) : 0.0;
  if (directed) {
    r.along_per_metre = along / double(directed);
    r.across_per_metre = across / double(directed);
  }
  return r;
}

TranslationErrors mean_translation(const std::vector<TranslationErrors>& v) {
  TranslationErrors m;
  std::array<long, 7> seqs{};
  long with_pairs = 0;
  for (const auto& e : v) {
    m.travelled_m += e.travelled_m;
    bool any = false;
    for (size_t w = 0; w < 7; ++w)
      if (e.pairs[w]) {
        m.error_m[w] += e.error_m[w];
        m.pairs[w] += e.pairs[w];
        ++seqs[w];
        any = true;
      }
    if (any) {
      m.per_metre += e.per_metre;
      m.along_per_metre += e.along_per_metre;
      m.across_per_metre += e.across_per_metre;
      ++with_pairs;
    }
  }
  for (size_t w = 0; w < 7; ++w)
    if (seqs[w]) m.error_m[w] /= double(seqs[w]);
  if (with_pairs) {
    m.per_metre /= double(with_pairs);
    m.along_per_metre /= double(with_pairs);
    m.across_per_metre /= double(with_pairs);
  }
  return m;
}

}  // namespace psp::eval
