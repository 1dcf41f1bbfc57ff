// psp acc-plot: the paper's Fig. 3(a): one IMU's acceleration for one clip replayed on bodies of
// different heights (template scaled, contact-consistent translation, clean signals).
#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "apps/psp/commands.h"
#include "body/body_tables.h"
#include "core/error.h"
#include "render/plot.h"
#include "retarget/motion_file.h"
#include "synth/contact_translation.h"
#include "synth/imu_sim.h"

namespace psp::apps {

namespace {
struct AccPlotArgs {
  std::string motion, out, imu = "pelvis", axis = "y";
  std::vector<double> heights = {177, 110};
  double seconds = 6;
  bool tpose_first = false;
};

void run_acc_plot(const AccPlotArgs& a) {
  int imu = -1;
  for (int k = 0; k < kImus; ++k)
    if (a.imu == kImuNames[size_t(k)]) imu = k;
  if (imu < 0)
    throw Error(
        "--imu: expected left_forearm, right_forearm, left_lower_leg, right_lower_leg, head or "
        "pelvis");
  const int ax = a.axis == "x"      ? 0
                 : a.axis == "y"    ? 1
                 : a.axis == "z"    ? 2
                 : a.axis == "norm" ? 3
                                    : throw Error("--axis: x, y, z or norm");
  retarget::MotionLoadParams lp;
  if (a.tpose_first) retarget::use_tpose_first_frame(lp);
  const body::Motion gt = retarget::load_motion(a.motion, lp);
  const auto& tables = body::embedded_tables();
  const double colours[][3] = {{0.1, 0.3, 0.8}, {0.85, 0.3, 0.1}, {0.1, 0.6, 0.2}, {0.5, 0.2, 0.6}};
  std::vector<render::Series> series;
  for (size_t i = 0; i < a.heights.size(); ++i) {
    const double h = a.heights[i] / 100, k = h / tables.template_body.shape.height;
    const body::BodyShape shape = body::scale_to_height(tables.template_body.shape, h);
    std::array<Vec3, kImus> offs = tables.template_body.imu_offsets;
    for (auto& o : offs) o *= k;
    const synth::ImuFrames f = synth::simulate_clean(synth::replay_on_body(gt, shape), offs);
    render::Series s;
    s.label = fmt::format("{:.0f} cm body", a.heights[i]);
    s.r = colours[i % 4][0];
    s.g = colours[i % 4][1];
    s.b = colours[i % 4][2];
    for (int t = 0; t < f.n_frames() && t / f.fps <= a.seconds; ++t) {
      const Vec3& v = f.acc_m[size_t(t)][size_t(imu)];
      s.x.push_back(t / f.fps);
      s.y.push_back(ax == 3 ? v.norm() : v[ax]);
    }
    series.push_back(std::move(s));
  }
  render::PlotParams pp;
  pp.title = fmt::format("{} IMU free acceleration ({}), {}", a.imu, a.axis,
                         std::filesystem::path(a.motion).filename().string());
  pp.x_label = "time (s)";
  pp.y_label = "m/s^2";
  render::plot_png(series, a.out, pp);
  std::printf("%s\n", a.out.c_str());
}
}  // namespace

void add_acc_plot(CLI::App& app) {
  auto a = std::make_shared<AccPlotArgs>();
  CLI::App* cmd = app.add_subcommand(
      "acc-plot",
      "plot one IMU's acceleration for a clip on bodies of several heights (paper Fig. 3a)");
  cmd->add_option("MOTION", a->motion, "motion file")->required()->check(CLI::ExistingFile);
  cmd->add_option("OUT", a->out, "output PNG")->required();
  cmd->add_option("--heights", a->heights, "body statures in cm (template scaled)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--imu", a->imu, "which sensor")->capture_default_str();
  cmd->add_option("--axis", a->axis, "x, y, z or norm")->capture_default_str();
  cmd->add_option("--seconds", a->seconds, "length shown")->capture_default_str();
  cmd->add_flag("--tpose-first", a->tpose_first, "frame 0 is a T-pose (CMU iClone)");
  cmd->callback([a] { run_acc_plot(*a); });
}

}  // namespace psp::apps
