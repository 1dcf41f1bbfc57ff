// psp net-eval: scores trained networks on any `psp synth` folder — R_a per IMU and R_v against
// feeding their inputs unchanged, the estimators with the digest 4.1 metrics. Torch-free: it runs
// the exported weights through the Eigen inference the tracker uses.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "eval/estimator_eval.h"
#include "eval/figures.h"
#include "eval/retarget_eval.h"
#include "io/data_dir.h"
#include "nn/fast_net.h"
#include "nn/pose_features.h"
#include "render/plot.h"
#include "synth/synth_clip.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct NetEvalArgs {
  std::string models, data, json, plot;
  std::string nets = "ra,rv,pip,pnp";
  int max_clips = 0;
};

void run_net_eval(const NetEvalArgs& a) {
  const std::string dir = io::resolve_model_dir(a.models);
  std::vector<std::string> files;
  for (const char* sub : {"val", "test", "train"})
    if (files.empty()) files = synth::npz_files((fs::path(a.data) / sub).string());
  if (files.empty()) files = synth::npz_files(a.data);
  if (files.empty()) throw Error(a.data + ": no npz files (in it or its val/, test/, train/)");
  if (a.max_clips > 0 && int(files.size()) > a.max_clips) files.resize(size_t(a.max_clips));
  const std::vector<synth::SynthClip> clips =
      synth::load_synth_clips(files, fs::path(a.data).filename().string());
  double hmin = 1e9, hmax = 0;
  for (const auto& c : clips)
    hmin = std::min(hmin, c.tgt_height), hmax = std::max(hmax, c.tgt_height);
  nlohmann::json out;
  out["data"] = a.data;
  out["clips"] = clips.size();
  out["target_height_m"] = {hmin, hmax};
  std::stringstream names(a.nets);
  for (std::string n; std::getline(names, n, ',');) {
    if (n == "ra" || n == "rv") {
      const nn::FastNet net = nn::load_fast_net(dir + "/" + n + ".npz");
      out[n] = eval::retarget_score(net, n == "ra" ? nn::SubNet::ra : nn::SubNet::rv, clips);
    } else {
      const nn::EstimatorModel m = nn::load_estimator(dir, nn::estimator_kind(n));
      const eval::EstimatorScore s = eval::score_estimator(m, clips);
      out[n] = {{"sip_deg", s.pose.sip_deg},
                {"angle_deg", s.pose.angle_deg},
                {"joint_cm", s.pose.joint_cm},
                {"jitter_kms3", s.pose.jitter_kms3},
                {"gt_jitter_kms3", s.pose.gt_jitter_kms3},
                {"contact_accuracy", s.contact_accuracy},
                {"velocity_rmse", s.velocity_rmse},
                {"nonfinite", s.nonfinite},
                {"us_per_frame", s.us_per_frame},
                {"frames", s.pose.frames}};
    }
  }
  if (!a.plot.empty()) eval::plot_fig3(nn::load_fast_net(dir + "/ra.npz"), clips.front(), a.plot);
  if (!a.json.empty()) write_text_file(a.json, out.dump(2) + "\n");
  std::printf("%s\n", out.dump(2).c_str());
}

}  // namespace

void add_net_eval(CLI::App& app) {
  auto a = std::make_shared<NetEvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "net-eval", "score trained networks (R_a, R_v, estimators) on a psp synth folder");
  cmd->add_option("--data", a->data, "psp synth output (its val/, test/ or train/ npz)")
      ->required();
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->add_option("--nets", a->nets, "comma list of ra, rv, pip, pnp")->capture_default_str();
  cmd->add_option("--max-clips", a->max_clips, "only the first N clips (0 = all)")
      ->capture_default_str();
  cmd->add_option("--json", a->json, "also write the result here");
  cmd->add_option(
      "--plot", a->plot,
      "paper Fig. 3 for the first clip: pelvis acceleration, measured / R_a / template (PNG)");
  cmd->callback([a] { run_net_eval(*a); });
}

}  // namespace psp::apps
