#include "eval/shape_eval.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"
#include "core/progress.h"
#include "synth/dataset.h"
#include "synth/synth_clip.h"

namespace psp::eval {

bool ShapeEvalParams::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (seconds.empty() || !std::is_sorted(seconds.begin(), seconds.end()) || seconds[0] <= 0)
    return fail("seconds: ascending window lengths > 0 expected");
  if (bodies < 1) return fail("bodies must be >= 1");
  return sampling.validate(error) && tempo.validate(error) && shape.validate(error);
}

namespace {

// the body's signals over a seeded series of the clips (each at the drawn tempo), at least
// `seconds` long
std::vector<ImuFrame> series(const std::vector<body::Motion>& clips, const synth::SampledBody& b,
                             double seconds, bool noise, const synth::AugmentDraw& tempo,
                             std::uint64_t seed) {
  std::vector<size_t> order(clips.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<ImuFrame> frames;
  const double fps = clips[0].fps;
  for (size_t k = 0; double(frames.size()) < seconds * fps; ++k) {
    const body::Motion& m = clips[order[k % order.size()]];
    if (m.n_frames() < 2) continue;
    synth::SequenceParams sp;
    sp.realistic_noise = noise;
    sp.seed = seed * 1000003 + k;
    const synth::AugmentParams aug = synth::draw_augment(tempo, sp.seed, false, b.shape);
    const synth::SynthClip c = synth::decode_synth_clip(
        synth::make_sequence(aug.identity() ? m : synth::augment(m, aug), b, sp),
        "shape evaluation clip");
    frames.insert(frames.end(), c.tgt_imu.begin(), c.tgt_imu.end());
  }
  return frames;
}

}  // namespace

ShapeEvalSummary evaluate_shape(const pipeline::ShapeModel& model,
                                const std::vector<body::Motion>& clips, const ShapeEvalParams& p,
                                const body::GrowthTables* cdc) {
  std::string err;
  if (!p.validate(&err)) throw Error("shape evaluation: " + err);
  if (clips.empty()) throw Error("shape evaluation: no clips");
  for (const body::Motion& m : clips)
    if (std::abs(m.fps - clips[0].fps) > 1e-6)
      throw Error("shape evaluation: clips at other rates");
  ShapeEvalSummary s;
  const size_t L = p.seconds.size();
  s.mae_cm.assign(L, 0);
  s.mae_children_cm.assign(L, 0);
  s.bias_cm.assign(L, 0);
  s.within_1sigma.assign(L, 0);
  s.mean_sigma_cm.assign(L, 0);
  Progress bar("shape eval", p.bodies);
  int children = 0;
  for (int k = 0; k < p.bodies; ++k) {
    const synth::SampledBody b = synth::sample_body(p.sampling, p.seed, k, cdc);
    const std::vector<ImuFrame> frames = series(clips, b, p.seconds.back(), p.realistic_noise,
                                                p.tempo, p.seed * 7919 + std::uint64_t(k));
    ShapeEvalRow row;
    row.true_m = b.shape.height;
    row.age = b.age;
    row.sex = b.sex;
    const bool child = row.true_m < 1.30;
    children += child;
    const std::vector<pipeline::ShapeEstimate> est =
        pipeline::estimates_after(model, frames, p.seconds, p.shape);
    for (size_t w = 0; w < L; ++w) {
      const pipeline::ShapeEstimate& e = est[w];
      row.est_m.push_back(e.height_m);
      row.sigma_m.push_back(e.sigma_m);
      const double err_cm = std::abs(e.height_m - row.true_m) * 100;
      s.mae_cm[w] += err_cm;
      s.bias_cm[w] += (e.height_m - row.true_m) * 100;
      if (child) s.mae_children_cm[w] += err_cm;
      s.within_1sigma[w] += err_cm <= e.sigma_m * 100;
      s.mean_sigma_cm[w] += e.sigma_m * 100;
    }
    s.rows.push_back(row);
    bar.tick(1, b.describe());
  }
  bar.done();
  for (size_t w = 0; w < L; ++w) {
    s.mae_cm[w] /= p.bodies;
    s.bias_cm[w] /= p.bodies;
    s.mae_children_cm[w] = children ? s.mae_children_cm[w] / children : NAN;
    s.within_1sigma[w] /= p.bodies;
    s.mean_sigma_cm[w] /= p.bodies;
  }
  return s;
}

}  // namespace psp::eval
