#include "pipeline/shape_estimate.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/field_check.h"
#include "core/text_reader.h"
#include "nn/pose_features.h"
#include "pipeline/mirror.h"

namespace psp::pipeline {

bool ShapeCalibration::validate(std::string* error) const {
  bool rows_ok = !rows.empty();
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    bool finite = std::isfinite(r.c0) && std::isfinite(r.sigma_slope) && std::isfinite(r.d_mean);
    for (double x : r.w) finite = finite && std::isfinite(x);
    for (double x : r.q) finite = finite && std::isfinite(x);
    for (int i = 0; i < kShapeFeatures; ++i) finite = finite && r.lo[size_t(i)] <= r.hi[size_t(i)];
    rows_ok = rows_ok && finite && r.sigma_log > 0 && r.moving_s > 0 &&
              (k == 0 || r.moving_s > rows[k - 1].moving_s);
  }
  return FieldCheck(error)
      .need(band_low_hz > 0, "band_low_hz", band_low_hz, "> 0 Hz")
      .need(band_high_hz > band_low_hz && band_high_hz < 15, "band_high_hz", band_high_hz,
            "above band_low_hz, < 15 Hz")
      .need(warmup_s >= 0, "warmup_s", warmup_s, ">= 0 s")
      .need(still_gyro >= 0, "still_gyro", still_gyro, ">= 0 rad/s")
      .need(segment_s >= 0, "segment_s", segment_s, ">= 0 s (0: off)")
      .need(segment_power >= 0, "segment_power", segment_power, ">= 0")
      .need(rows_ok, "rows", double(rows.size()),
            "at least one; finite, lo <= hi, sigma_log > 0, moving_s > 0 and ascending")
      .need(!networks.empty() && networks.size() <= 4, "networks", double(networks.size()),
            "1 to 4 kinematic networks")
      .ok();
}

bool ShapeParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(min_moving_s > 0, "min_moving_s", min_moving_s, "> 0 s")
      .need(prior_mean_m > 0.5 && prior_mean_m < 2.5, "prior_mean_m", prior_mean_m, "0.5 .. 2.5")
      .need(prior_sigma_m > 0, "prior_sigma_m", prior_sigma_m, "> 0")
      .need(sigma_floor_m >= 0, "sigma_floor_m", sigma_floor_m, ">= 0")
      .need(confident_sigma_m > 0, "confident_sigma_m", confident_sigma_m, "> 0")
      .need(usable_sigma_m >= confident_sigma_m, "usable_sigma_m", usable_sigma_m,
            ">= confident_sigma_m")
      .ok();
}

ShapeModel make_shape_model(std::vector<nn::FastNet> kin,
                            const std::vector<std::array<double, 2>>& kin_band_hz,
                            const ShapeCalibration& cal, double fps) {
  std::string err;
  if (!cal.validate(&err)) throw Error("shape calibration: " + err);
  if (kin.empty() || kin.size() != kin_band_hz.size() || kin.size() != cal.networks.size())
    throw Error(fmt::format("shape estimate: {} kinematic networks for a calibration of {}",
                            kin.size(), cal.networks.size()));
  if (!(fps > 4 * cal.band_high_hz)) throw Error("shape estimate: the sample rate is too low");
  ShapeModel m;
  for (size_t k = 0; k < kin.size(); ++k) {
    const auto& b = kin_band_hz[k];
    const bool banded = b[0] > 0 || b[1] > 0;
    if (banded &&
        (std::abs(b[0] - cal.band_low_hz) > 1e-9 || std::abs(b[1] - cal.band_high_hz) > 1e-9))
      throw Error(fmt::format(
          "the kinematic network {} predicts the band {}-{} Hz, the calibration compares {}-{} "
          "Hz (psp shape-fit takes the network's band)",
          cal.networks[k], b[0], b[1], cal.band_low_hz, cal.band_high_hz));
    const int in = kin[k].config.in;
    if ((in != nn::kKinInputs && in != nn::kKinInputsRatios) || kin[k].config.out != 15)
      throw Error(
          fmt::format("the kinematic network {}: {} inputs, {} outputs (90 or 96 inputs "
                      "and 15 outputs expected; psp train --net kin)",
                      cal.networks[k], in, kin[k].config.out));
    m.kin_ratios = m.kin_ratios || in == nn::kKinInputsRatios;
    m.kin.push_back({std::move(kin[k]), banded});
  }
  m.cal = cal;
  m.fps = fps;
  m.band = band_pass(cal.band_low_hz, cal.band_high_hz, fps);
  return m;
}

ShapeModel make_shape_model(nn::FastNet kin, const ShapeCalibration& cal, double fps,
                            std::array<double, 2> kin_band_hz) {
  std::vector<nn::FastNet> nets;
  nets.push_back(std::move(kin));
  ShapeCalibration one = cal;
  one.networks.resize(1);
  return make_shape_model(std::move(nets), {kin_band_hz}, one, fps);
}

ShapeCalibration read_shape_calibration(const std::string& path) {
  ShapeCalibration c;
  std::string field = "format";
  try {
    const nlohmann::json j = nlohmann::json::parse(TextFile::load(path).content());
    // format 3: linear rows with a constant sigma (what the defaults of q, lo, hi, slope give)
    const std::string format = j.at("format").get<std::string>();
    if (format != "psp-shape-calibration-4" && format != "psp-shape-calibration-3")
      throw Error(path + ": format: psp-shape-calibration-4 expected (psp shape-fit writes it)");
    for (auto [name, v] : {std::pair{"band_low_hz", &c.band_low_hz},
                           {"band_high_hz", &c.band_high_hz},
                           {"warmup_s", &c.warmup_s},
                           {"still_gyro", &c.still_gyro}}) {
      field = name;
      *v = j.at(name).get<double>();
    }
    field = "segment_s";  // older files: off
    c.segment_s = j.value("segment_s", 0.0);
    field = "segment_power";
    c.segment_power = j.value("segment_power", 1.0);
    field = "mirror";  // older files: no mirrored pass
    c.mirror = j.value("mirror", false);
    c.rows.clear();
    for (size_t k = 0; k < j.at("rows").size(); ++k) {
      const nlohmann::json& r = j.at("rows")[k];
      ShapeCalibration::Row row;
      field = "rows[" + std::to_string(k) + "]";
      row.moving_s = r.at("moving_s").get<double>();
      row.c0 = r.at("c0").get<double>();
      row.sigma_log = r.at("sigma_log").get<double>();
      const auto w = r.at("w").get<std::vector<double>>();
      if (w.size() != size_t(kShapeFeatures))
        throw Error(path + ": " + field + ".w: " + std::to_string(kShapeFeatures) +
                    " weights expected");
      std::copy(w.begin(), w.end(), row.w.begin());
      auto read_array = [&](const char* name, auto& out) {
        if (!r.contains(name)) return;
        const auto v = r.at(name).get<std::vector<double>>();
        if (v.size() != out.size())
          throw Error(fmt::format("{}: {}.{}: {} values expected", path, field, name, out.size()));
        std::copy(v.begin(), v.end(), out.begin());
      };
      read_array("q", row.q);
      read_array("lo", row.lo);
      read_array("hi", row.hi);
      row.sigma_slope = r.value("sigma_slope", 0.0);
      row.d_mean = r.value("d_mean", 0.0);
      c.rows.push_back(row);
    }
    field = "networks";  // older files: the one network, kin
    c.networks = j.value("networks", std::vector<std::string>{"kin"});
    c.fitted_on = j.value("fitted_on", "");
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + field + ": " + e.what());
  }
  std::string err;
  if (!c.validate(&err)) throw Error(path + ": " + err);
  return c;
}

void write_shape_calibration(const ShapeCalibration& c, const std::string& path) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : c.rows) {
    nlohmann::json row = {{"moving_s", r.moving_s},
                          {"c0", r.c0},
                          {"w", r.w},
                          {"q", r.q},
                          {"sigma_log", r.sigma_log},
                          {"sigma_slope", r.sigma_slope},
                          {"d_mean", r.d_mean}};
    // an unbounded range (no fit: JSON has no infinity) is left out, which reads back as it
    if (std::all_of(r.lo.begin(), r.lo.end(), [](double v) { return std::isfinite(v); }))
      row["lo"] = r.lo;
    if (std::all_of(r.hi.begin(), r.hi.end(), [](double v) { return std::isfinite(v); }))
      row["hi"] = r.hi;
    rows.push_back(row);
  }
  const nlohmann::json j = {{"format", "psp-shape-calibration-4"},
                            {"band_low_hz", c.band_low_hz},
                            {"band_high_hz", c.band_high_hz},
                            {"warmup_s", c.warmup_s},
                            {"still_gyro", c.still_gyro},
                            {"segment_s", c.segment_s},
                            {"segment_power", c.segment_power},
                            {"mirror", c.mirror},
                            {"rows", rows},
                            {"networks", c.networks},
                            {"fitted_on", c.fitted_on}};
  write_text_file(path, j.dump(2) + "\n");
}

std::array<double, kShapePairs> shape_pairs(const std::array<double, kShapeFeatures>& x) {
  const std::array<double, kShapeGroups> g{(x[0] + x[1]) / 2, (x[2] + x[3]) / 2, x[4],
                                           (x[5] + x[6]) / 2, (x[7] + x[8]) / 2, x[9]};
  static_assert(kLeafImus == 5 && kShapeGroups == 6, "groups: arms, legs, head; twice");
  std::array<double, kShapePairs> p{};
  size_t k = 0;
  for (int a = 0; a < kShapeGroups; ++a)
    for (int b = a; b < kShapeGroups; ++b) p[k++] = g[size_t(a)] * g[size_t(b)];
  return p;
}

double shape_decorrelation(const std::array<double, kShapeFeatures>& x) {
  double d = 0;
  for (int i = 0; i < kLeafImus; ++i) d += x[size_t(kLeafImus + i)] - x[size_t(i)];
  return d / kLeafImus;
}

double log_stature(const ShapeCalibration& cal, const std::array<double, kShapeFeatures>& raw,
                   double moving_s, double* sigma_log) {
  const auto& R = cal.rows;
  size_t k = 0;  // rows k and k + 1 bracket the seconds (or k = the nearest end)
  while (k + 1 < R.size() && R[k + 1].moving_s < moving_s) ++k;
  double f = 0;  // weight of row k + 1
  if (k + 1 < R.size() && moving_s > R[k].moving_s)
    f = std::log(moving_s / R[k].moving_s) / std::log(R[k + 1].moving_s / R[k].moving_s);
  const ShapeCalibration::Row& a = R[k];
  const ShapeCalibration::Row& b = R[std::min(k + 1, R.size() - 1)];
  std::array<double, kShapeFeatures> x = raw;
  for (size_t i = 0; i < x.size(); ++i)  // within what both rows' fits saw
    x[i] = std::clamp(x[i], std::min(a.lo[i], b.lo[i]), std::max(a.hi[i], b.hi[i]));
  const std::array<double, kShapePairs> pairs = shape_pairs(x);
  double y = (1 - f) * a.c0 + f * b.c0;
  for (size_t i = 0; i < x.size(); ++i) y += ((1 - f) * a.w[i] + f * b.w[i]) * x[i];
  for (size_t i = 0; i < pairs.size(); ++i) y += ((1 - f) * a.q[i] + f * b.q[i]) * pairs[i];
  if (sigma_log) {
    const double d = shape_decorrelation(raw);
    auto row_sigma = [d](const ShapeCalibration::Row& r) {
      return std::max(r.sigma_log + r.sigma_slope * (d - r.d_mean), 0.5 * r.sigma_log);
    };
    *sigma_log = (1 - f) * row_sigma(a) + f * row_sigma(b);
  }
  return y;
}

std::array<double, 2> kin_target_band(const std::string& dir, const std::string& name) {
  const std::string path = (std::filesystem::path(dir) / (name + ".json")).string();
  if (!std::filesystem::exists(path)) return {0, 0};
  try {
    const nlohmann::json j = nlohmann::json::parse(TextFile::load(path).content());
    if (!j.contains("target_band_hz")) return {0, 0};
    const auto b = j.at("target_band_hz").get<std::vector<double>>();
    if (b.size() != 2 || !(b[0] > 0 && b[1] > b[0]))
      throw Error(path + ": target_band_hz: [low, high] Hz with 0 < low < high expected");
    return {b[0], b[1]};
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": target_band_hz: " + e.what());
  }
}

ShapeModel load_shape_model(const std::string& dir, double fps) {
  return load_shape_model(
      dir, read_shape_calibration((std::filesystem::path(dir) / "shape_calibration.json").string()),
      fps);
}

ShapeModel load_shape_model(const std::string& dir, const ShapeCalibration& cal, double fps) {
  const std::filesystem::path d(dir);
  std::vector<nn::FastNet> nets;
  std::vector<std::array<double, 2>> bands;
  std::string net = d.string();
  try {
    for (const std::string& name : cal.networks) {
      net = (d / (name + ".npz")).string();
      nets.push_back(nn::load_fast_net(net));
      bands.push_back(kin_target_band(dir, name));
    }
    return make_shape_model(std::move(nets), bands, cal, fps);
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(d.string(), 0) == 0) throw;  // names its file already
    throw Error(net + ": " + what);
  }
}

size_t shape_sources(const ShapeModel& m) { return m.kin.size() * (m.cal.mirror ? 2 : 1); }

ShapeState make_shape_state(const ShapeModel& m) {
  ShapeState s;
  for (size_t k = 0; k < shape_sources(m); ++k)
    s.kin.push_back({nn::make_state(m.kin[k % m.kin.size()].net), {}, {}, {}});
  shape_reset(m, s);
  return s;
}

void shape_reset(const ShapeModel& m, ShapeState& s) {
  for (size_t k = 0; k < s.kin.size(); ++k) {
    nn::fast_reset(m.kin[k % m.kin.size()].net, s.kin[k].net);
    s.kin[k].predicted = {};
    s.kin[k].e_pp = s.kin[k].e_mp = s.kin[k].seg_pp = s.kin[k].seg_mp = {};
  }
  s.kin_input = s.kin_input_mirror = {};
  s.measured = {};
  s.e_mm = s.seg_mm = {};
  s.segment_frames = 0;
  s.have = false;
  s.frames = s.moving_frames = s.held_frames = 0;
}

namespace {

constexpr double kMinCorrelation = 0.1;
// the least weight of a segment: where no segment matches, the sums are the unweighted ones
constexpr double kMinSegmentWeight = 1e-6;

// the current segment's weight for leaf sensor i (1 when segments are off)
double segment_weight(const ShapeModel& m, const ShapeState& s, int i) {
  if (m.cal.segment_s <= 0) return 1;
  double c = 0;
  const double mm = s.seg_mm[size_t(i)];
  for (const ShapeState::Kin& k : s.kin) {
    const double pp = k.seg_pp[size_t(i)], den = std::sqrt(mm * pp);
    if (den > 0 && std::isfinite(den)) c += std::clamp(k.seg_mp[size_t(i)] / den, 0.0, 1.0);
  }
  return std::max(std::pow(c / double(s.kin.size()), m.cal.segment_power), kMinSegmentWeight);
}

// the current segment into the sums, weighted; a new segment starts
void flush_segment(const ShapeModel& m, ShapeState& s) {
  for (int i = 0; i < kLeafImus; ++i) {
    const double w = segment_weight(m, s, i);
    s.e_mm[size_t(i)] += w * s.seg_mm[size_t(i)];
    for (ShapeState::Kin& k : s.kin) {
      k.e_pp[size_t(i)] += w * k.seg_pp[size_t(i)];
      k.e_mp[size_t(i)] += w * k.seg_mp[size_t(i)];
    }
  }
  s.seg_mm = {};
  for (ShapeState::Kin& k : s.kin) k.seg_pp = k.seg_mp = {};
  s.segment_frames = 0;
}

}  // namespace

void shape_step(const ShapeModel& m, ShapeState& s, const ImuFrame& frame) {
  if (frame_finite(frame)) {
    s.last = frame;
    s.have = true;
  } else {
    ++s.held_frames;
  }
  ++s.frames;
  if (!s.have) return;
  const ImuFrame& f = s.last;
  float x[nn::kKinInputsRatios], y[15], a[15];
  double mm[15];
  nn::kin_input(f, m.fps, s.kin_input, x, m.kin_ratios);
  nn::relative_acc(f, a);
  const bool counts = double(s.frames) > m.cal.warmup_s * m.fps;
  double fastest = 0;
  for (int i = 0; i < kImus; ++i) fastest = std::max(fastest, f.gyro_m[size_t(i)].norm());
  if (counts && fastest >= m.cal.still_gyro) ++s.moving_frames;
  for (int k = 0; k < 15; ++k) {
    mm[k] = band_step(m.band, s.measured[size_t(k)], double(a[k]));
    if (counts) s.seg_mm[size_t(k / 3)] += mm[k] * mm[k];
  }
  // one source's prediction against the measurement: its segment's energies
  auto accumulate = [&](const KinNetwork& net, ShapeState::Kin& st, const float* pred) {
    for (int k = 0; k < 15; ++k) {
      const double pp = net.band_passed
                            ? double(pred[k])
                            : band_step(m.band, st.predicted[size_t(k)], double(pred[k]));
      if (!counts) continue;
      st.seg_pp[size_t(k / 3)] += pp * pp;
      st.seg_mp[size_t(k / 3)] += mm[k] * pp;
    }
  };
  float xm[nn::kKinInputsRatios], ym[15], back[15];
  if (m.cal.mirror) {
    ImuFrame fm;
    mirror_frame(f, fm);
    nn::kin_input(fm, m.fps, s.kin_input_mirror, xm, m.kin_ratios);
  }
  const size_t N = m.kin.size();
  for (size_t n = 0; n < N; ++n) {
    if (!m.cal.mirror) {
      nn::fast_step(m.kin[n].net, s.kin[n].net, x, y);
      accumulate(m.kin[n], s.kin[n], y);
      continue;
    }
    nn::fast_step_pair(m.kin[n].net, s.kin[n].net, s.kin[N + n].net, x, xm, y, ym);
    mirror_leaf_vectors(ym, back);
    accumulate(m.kin[n], s.kin[n], y);
    accumulate(m.kin[n], s.kin[N + n], back);
  }
  if (!counts) return;
  ++s.segment_frames;
  if (m.cal.segment_s <= 0 || double(s.segment_frames) >= m.cal.segment_s * m.fps)
    flush_segment(m, s);
}

ShapeEstimate shape_current(const ShapeModel& m, const ShapeState& s, const ShapeParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("shape estimate: " + err);
  ShapeEstimate e;
  e.seconds = double(s.frames) / m.fps;
  e.moving_seconds = double(s.moving_frames) / m.fps;
  bool ratios = true;
  const double share = 1.0 / double(s.kin.size());  // the sources' features averaged
  for (size_t n = 0; n < s.kin.size() && ratios; ++n)
    for (int i = 0; i < kLeafImus; ++i) {
      const double w = segment_weight(m, s, i);  // the unfinished segment, weighted as it stands
      const auto& k = s.kin[n];
      const size_t j = size_t(i);
      const double mm = s.e_mm[j] + w * s.seg_mm[j], pp = k.e_pp[j] + w * k.seg_pp[j];
      ratios = ratios && mm > 0 && pp > 0 && std::isfinite(mm) && std::isfinite(pp);
      if (!ratios) break;
      // a prediction hardly correlated with the measurement (correlation < kMinCorrelation)
      // gives no cross-energy estimate: bounded there instead of the logarithm of a tiny (or
      // negative) mp
      const double mp = std::max(k.e_mp[j] + w * k.seg_mp[j], kMinCorrelation * std::sqrt(mm * pp));
      e.features[size_t(i)] += share * 0.5 * std::log(mm / pp);
      e.features[size_t(kLeafImus + i)] += share * std::log(mm / mp);
    }
  if (!ratios) e.features = {};
  if (!ratios || e.moving_seconds < p.min_moving_s) {
    e.height_m = p.prior_mean_m;
    e.sigma_m = p.prior_sigma_m;
    e.message = !s.have ? "no frame with all six sensors: the estimate needs every one"
                : e.seconds < p.min_moving_s
                    ? "too short: a few seconds of motion at least"
                    : "the wearer hardly moved: the signals say nothing about size (walk, swing "
                      "the arms, a few seconds more)";
    return e;
  }
  double sl = 0;
  const double log_h = log_stature(m.cal, e.features, e.moving_seconds, &sl);
  e.height_m = std::clamp(std::exp(log_h), 0.5, 2.5);
  e.sigma_m = std::hypot(e.height_m * sl, p.sigma_floor_m);
  e.informative = true;
  e.confident = e.sigma_m <= p.confident_sigma_m;
  e.usable = e.sigma_m <= p.usable_sigma_m;
  e.message = e.confident ? "confident"
              : e.usable  ? "usable (better than the prior); more motion narrows it"
                          : "uncertain: more (and livelier) motion narrows it";
  return e;
}

std::vector<ShapeEstimate> estimates_after(const ShapeModel& m, const std::vector<ImuFrame>& frames,
                                           const std::vector<double>& seconds,
                                           const ShapeParams& p) {
  ShapeState s = make_shape_state(m);
  std::vector<ShapeEstimate> out;
  size_t t = 0;
  for (double sec : seconds) {
    const size_t n = std::min(frames.size(), size_t(sec * m.fps));
    for (; t < n; ++t) shape_step(m, s, frames[t]);
    out.push_back(shape_current(m, s, p));
  }
  return out;
}

ShapeEstimate estimate_stature(const ShapeModel& m, const std::vector<ImuFrame>& frames,
                               const ShapeParams& p) {
  ShapeState s = make_shape_state(m);
  for (const ImuFrame& f : frames) shape_step(m, s, f);
  return shape_current(m, s, p);
}

namespace {

ShapeCalibration::Row fit_row(const std::vector<const ShapeSample*>& samples) {
  const long n = long(samples.size());
  Eigen::MatrixXd A(n, 1 + kShapeFeatures + kShapePairs);
  Eigen::VectorXd y(n), d(n);
  ShapeCalibration::Row row;
  row.moving_s = 0;
  row.lo.fill(HUGE_VAL);
  row.hi.fill(-HUGE_VAL);
  for (long k = 0; k < n; ++k) {
    const auto& x = samples[size_t(k)]->features;
    const std::array<double, kShapePairs> pairs = shape_pairs(x);
    A(k, 0) = 1;
    for (int i = 0; i < kShapeFeatures; ++i) A(k, 1 + i) = x[size_t(i)];
    for (int i = 0; i < kShapePairs; ++i) A(k, 1 + kShapeFeatures + i) = pairs[size_t(i)];
    for (size_t i = 0; i < x.size(); ++i)
      row.lo[i] = std::min(row.lo[i], x[i]), row.hi[i] = std::max(row.hi[i], x[i]);
    y(k) = std::log(samples[size_t(k)]->height_m);
    d(k) = shape_decorrelation(x);
    row.moving_s += samples[size_t(k)]->moving_seconds / double(n);
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(y);
  row.c0 = c(0);
  for (int i = 0; i < kShapeFeatures; ++i) row.w[size_t(i)] = c(1 + i);
  for (int i = 0; i < kShapePairs; ++i) row.q[size_t(i)] = c(1 + kShapeFeatures + i);
  // residuals of a least-squares fit understate the error by n / (n - p)
  const Eigen::VectorXd res = A * c - y;
  row.sigma_log = std::sqrt(res.squaredNorm() / double(std::max(n - A.cols(), 1L)));
  row.sigma_log = std::max(row.sigma_log, 1e-4);
  // E|res| = sqrt(2 / pi) sigma for a normal error: |res| regressed on d gives sigma's slope
  row.d_mean = d.mean();
  const Eigen::VectorXd dc = d.array() - row.d_mean;
  if (dc.squaredNorm() > 0)
    row.sigma_slope =  // never more confident for a worse match
        std::max(0.0, std::sqrt(M_PI / 2) * dc.dot(res.cwiseAbs()) / dc.squaredNorm());
  return row;
}

}  // namespace

ShapeCalibration fit_shape_calibration(const std::vector<ShapeSample>& samples,
                                       const ShapeCalibration& base) {
  std::map<double, std::vector<const ShapeSample*>> by_window;
  for (const ShapeSample& s : samples) by_window[s.window_s].push_back(&s);
  ShapeCalibration c = base;
  c.rows.clear();
  for (const auto& [window, group] : by_window) {
    if (group.size() < 10)
      throw Error("shape fit: 10 samples at least per window (" + std::to_string(window) +
                  " s: " + std::to_string(group.size()) + ")");
    c.rows.push_back(fit_row(group));
  }
  if (c.rows.empty()) throw Error("shape fit: no samples");
  std::sort(c.rows.begin(), c.rows.end(),
            [](const auto& a, const auto& b) { return a.moving_s < b.moving_s; });
  for (size_t k = 1; k < c.rows.size(); ++k)  // equal seconds of motion: keep them ascending
    c.rows[k].moving_s = std::max(c.rows[k].moving_s, c.rows[k - 1].moving_s * 1.001);
  return c;
}

}  // namespace psp::pipeline
