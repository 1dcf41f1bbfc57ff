#include "pipeline/shape_estimate.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/field_check.h"
#include "nn/pose_features.h"

namespace psp::pipeline {

bool ShapeParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(window >= 30, "window", window, ">= 30 frames")
      .need(stride >= 1, "stride", stride, ">= 1 frame")
      .need(still_gyro >= 0, "still_gyro", still_gyro, ">= 0 rad/s")
      .need(prior_mean_m > 0.5 && prior_mean_m < 2.5, "prior_mean_m", prior_mean_m, "0.5 .. 2.5")
      .need(prior_sigma_m > 0, "prior_sigma_m", prior_sigma_m, "> 0")
      .need(sigma_floor_m >= 0, "sigma_floor_m", sigma_floor_m, ">= 0")
      .need(independent_windows >= 1, "independent_windows", independent_windows, ">= 1")
      .need(confident_sigma_m > 0, "confident_sigma_m", confident_sigma_m, "> 0")
      .ok();
}

nn::FastNet load_shape_net(const std::string& model_dir) {
  const std::string path = (std::filesystem::path(model_dir) / "shape.npz").string();
  nn::FastNet net = nn::load_fast_net(path);
  if (net.config.in != 75 || net.config.out != 2)
    throw Error(path + ": not a shape network (75 inputs, 2 outputs expected)");
  return net;
}

namespace {

bool finite(const ImuFrame& f) {
  for (int i = 0; i < kImus; ++i)
    if (!f.acc_m[size_t(i)].allFinite() || !f.R_mb[size_t(i)].allFinite() ||
        !f.gyro_m[size_t(i)].allFinite())
      return false;
  return true;
}

struct Window {
  double mean_m, var_m2;
  bool moving;
};

// one window through a fresh network state: its last frame's (mean, variance), and whether the
// fastest sensor turned faster than still_gyro (p90) in it
Window run_window(const nn::FastNet& net, nn::FastState& st, const std::vector<ImuFrame>& frames,
                  size_t begin, size_t end, const ShapeParams& p) {
  nn::fast_reset(net, st);
  float x[75] = {}, y[2] = {};
  bool have = false;
  std::array<std::vector<double>, kImus> speed;
  for (size_t t = begin; t < end; ++t) {
    if (finite(frames[t])) {  // a frame with a lost sample: the last good input again
      nn::shape_input(frames[t], x);
      have = true;
      for (int i = 0; i < kImus; ++i)
        speed[size_t(i)].push_back(frames[t].gyro_m[size_t(i)].norm());
    }
    if (have) nn::fast_step(net, st, x, y);
  }
  double fastest = 0;
  for (auto& s : speed) {
    if (s.empty()) continue;
    const size_t k = s.size() * 9 / 10;
    std::nth_element(s.begin(), s.begin() + long(k), s.end());
    fastest = std::max(fastest, s[k]);
  }
  const double lv = std::clamp(double(y[1]), -10.0, 6.0);
  return {nn::kShapeMeanM + nn::kShapeScaleM * double(y[0]),
          nn::kShapeScaleM * nn::kShapeScaleM * std::exp(lv), have && fastest >= p.still_gyro};
}

}  // namespace

ShapeEstimate estimate_stature(const nn::FastNet& net, const std::vector<ImuFrame>& frames,
                               double fps, const ShapeParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("shape estimate: " + err);
  ShapeEstimate e;
  e.seconds = double(frames.size()) / fps;
  nn::FastState st = nn::make_state(net);
  const size_t n = frames.size(), w = size_t(p.window);
  std::vector<std::pair<size_t, size_t>> spans;
  if (n <= w) {
    if (n >= 30) spans.emplace_back(0, n);
  } else {
    for (size_t b = 0; b + w <= n; b += size_t(p.stride)) spans.emplace_back(b, b + w);
    if (spans.back().second < n) spans.emplace_back(n - w, n);  // the tail too
  }
  double sum_w = 0, sum_wm = 0;
  for (const auto& [b, end] : spans) {
    const Window win = run_window(net, st, frames, b, end, p);
    ++e.windows;
    if (!win.moving || !std::isfinite(win.mean_m) || !(win.var_m2 > 0)) continue;
    ++e.moving_windows;
    sum_w += 1 / win.var_m2;
    sum_wm += win.mean_m / win.var_m2;
  }
  if (!e.moving_windows) {
    e.height_m = p.prior_mean_m;
    e.sigma_m = p.prior_sigma_m;
    e.message = e.windows ? "the wearer hardly moved: the signals say nothing about size (walk, "
                            "swing the arms, a few seconds more)"
                          : "too short: half a second of signal at least";
    return e;
  }
  e.informative = true;
  // n windows carry min(n, independent_windows) windows' worth of evidence
  const double moving = double(e.moving_windows);
  const double var = moving / std::min(moving, p.independent_windows) / sum_w;
  e.height_m = sum_wm / sum_w;
  e.sigma_m = std::sqrt(var + p.sigma_floor_m * p.sigma_floor_m);
  e.confident = e.sigma_m <= p.confident_sigma_m;
  e.message = e.confident ? "confident" : "uncertain: more (and livelier) motion narrows it";
  return e;
}

}  // namespace psp::pipeline
