#include "eval/retarget_eval.h"

#include <cmath>

#include "train/sequences.h"

namespace psp::eval {

namespace {

// retargeter error per group of 3 outputs (IMU or joint), against the unchanged input, physical
// units
}  // namespace

nlohmann::json retarget_score(const nn::FastNet& net, nn::SubNet which,
                              const std::vector<synth::SynthClip>& clips) {
  const int groups = which == nn::SubNet::ra ? 6 : 24;
  const double unit = which == nn::SubNet::ra ? 30.0 : nn::kRvVelScale;
  std::vector<double> base(size_t(groups), 0), err(size_t(groups), 0);
  long frames = 0;
  nn::FastState st = nn::make_state(net);
  std::vector<float> y(size_t(net.config.out));
  for (const auto& c : clips) {
    const nn::Sequence s = train::make_sequence(which, c);
    nn::fast_reset(net, st);
    for (int t = 0; t < s.frames; ++t) {
      const float* x = &s.x[size_t(t) * size_t(net.config.in)];
      const float* target = &s.y[size_t(t) * size_t(net.config.out)];
      nn::fast_step(net, st, x, y.data());
      for (int k = 0; k < net.config.out; ++k) {
        base[size_t(k / 3)] += std::pow((x[k] - target[k]) * unit, 2);
        err[size_t(k / 3)] += std::pow((y[size_t(k)] - target[k]) * unit, 2);
      }
    }
    frames += s.frames;
  }
  nlohmann::json j;
  double sb = 0, se = 0;
  for (int g = 0; g < groups; ++g) {
    sb += base[size_t(g)];
    se += err[size_t(g)];
    if (which == nn::SubNet::ra) {
      const double b = std::sqrt(base[size_t(g)] / double(3 * frames)),
                   e = std::sqrt(err[size_t(g)] / double(3 * frames));
      j["per_imu"][kImuNames[size_t(g)]] = {
          {"unchanged_rmse", b}, {"rmse", e}, {"reduction", b > 0 ? 1 - e / b : 0.0}};
    }
  }
  j["unchanged_rmse"] = std::sqrt(sb / double(3 * groups * frames));
  j["rmse"] = std::sqrt(se / double(3 * groups * frames));
  j["reduction"] = sb > 0 ? 1 - std::sqrt(se / sb) : 0.0;
  j["unit"] = which == nn::SubNet::ra ? "m/s^2" : "m/s";
  j["frames"] = frames;
  return j;
}

}  // namespace psp::eval
