#include "eval/figures.h"

#include <cmath>
#include <filesystem>

#include "render/plot.h"
#include "train/sequences.h"

namespace psp::eval {

namespace fs = std::filesystem;

void plot_fig3(const nn::FastNet& ra, const synth::SynthClip& c, const std::string& path) {
  const nn::Sequence s = train::make_sequence(nn::SubNet::ra, c);
  nn::FastState st = nn::make_state(ra);
  nn::fast_reset(ra, st);
  std::vector<float> y(18);
  render::Series in{
      "target body (" + std::to_string(int(std::lround(c.tgt_height * 100))) + " cm), measured",
      {},
      {},
      0.85,
      0.37,
      0.0};
  render::Series out{"R_a: retargeted to the template", {}, {}, 0.0, 0.45, 0.70};
  render::Series gt{"template (177 cm), simulated", {}, {}, 0.0, 0.0, 0.0};
  const int k = 3 * kRootImu + 1;  // pelvis, y
  for (int t = 0; t < s.frames; ++t) {
    nn::fast_step(ra, st, &s.x[size_t(t) * 41], y.data());
    const double time = t / c.fps;
    in.x.push_back(time), out.x.push_back(time), gt.x.push_back(time);
    in.y.push_back(s.x[size_t(t) * 41 + size_t(k)] * nn::kRaAccScale);
    out.y.push_back(y[size_t(k)] * nn::kRaAccScale);
    gt.y.push_back(s.y[size_t(t) * 18 + size_t(k)] * nn::kRaAccScale);
  }
  render::PlotParams p;
  p.title = "pelvis vertical free acceleration (" + fs::path(c.path).stem().string() + ")";
  p.x_label = "time (s)";
  p.y_label = "m/s^2";
  render::plot_png({gt, in, out}, path, p);
}

}  // namespace psp::eval
