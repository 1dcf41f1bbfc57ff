// psp shape-eval --motions ... [--mode paper|realistic] [--bodies N] [--seconds S...]: the stature
// estimate (psp shape) against the truth on bodies drawn across the range, each doing held-out
// clips (the test split by default) for S seconds (eval/shape_eval.h, docs/shape.md).
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>

#include "apps/psp/commands.h"
#include "apps/psp/motion_options.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "eval/shape_eval.h"
#include "io/data_dir.h"
#include "render/plot.h"
#include "retarget/motion_file.h"
#include "synth/split.h"

namespace psp::apps {

namespace {

struct ShapeEvalArgs {
  std::vector<std::string> motions;
  std::string split = "test", mode = "paper", models, data, json, plots;
  std::vector<double> height_range, age_range, speed_range;
  int max_clips = 150;
  eval::ShapeEvalParams params;
};

// the error against true stature (10 cm bins, one line per window length) and against the
// window length (all bodies, and those under 130 cm)
void plot_shape(const eval::ShapeEvalSummary& s, const std::vector<double>& seconds,
                const std::string& dir, const std::string& what) {
  std::filesystem::create_directories(dir);
  const double colours[][3] = {{0.85, 0.37, 0.0}, {0.0, 0.45, 0.70}, {0.0, 0.62, 0.45},
                               {0.8, 0.6, 0.7},   {0.9, 0.6, 0.0},   {0.35, 0.7, 0.9}};
  std::vector<render::Series> by_height;
  for (size_t w = 0; w < seconds.size(); ++w) {
    std::map<int, std::pair<double, int>> bins;  // 10 cm bin -> (sum of |error|, count)
    for (const auto& r : s.rows) {
      auto& b = bins[int(std::floor(r.true_m * 10))];
      b.first += std::abs(r.est_m[w] - r.true_m) * 100, ++b.second;
    }
    render::Series line{fmt::format("{:g} s", seconds[w]),
                        {},
                        {},
                        colours[w % 6][0],
                        colours[w % 6][1],
                        colours[w % 6][2]};
    for (const auto& [bin, v] : bins)
      line.x.push_back(bin * 10 + 5), line.y.push_back(v.first / v.second);
    by_height.push_back(line);
  }
  render::PlotParams pp;
  pp.title = "stature from the sensors: error against true stature (" + what + ")";
  pp.x_label = "true stature (cm, 10 cm bins)";
  pp.y_label = "mean |error| (cm)";
  render::plot_png(by_height, dir + "/shape_error_vs_stature.png", pp);
  render::Series all{"all bodies", seconds, s.mae_cm, 0.0, 0.45, 0.70},
      kids{"under 130 cm", seconds, s.mae_children_cm, 0.85, 0.37, 0.0},
      sig{"stated sigma", seconds, s.mean_sigma_cm, 0.5, 0.5, 0.5};
  pp.title = "stature from the sensors: error against seconds of motion (" + what + ")";
  pp.x_label = "seconds of signal";
  render::plot_png({all, kids, sig}, dir + "/shape_error_vs_seconds.png", pp);
}

void run_shape_eval(ShapeEvalArgs& a) {
  synth::BodySamplingParams& bp = a.params.sampling;
  if (a.mode != "paper" && a.mode != "realistic")
    throw Error("--mode: expected paper or realistic, got '" + a.mode + "'");
  bp.mode = a.mode == "paper" ? synth::BodySamplingParams::Mode::kPaper
                              : synth::BodySamplingParams::Mode::kRealistic;
  if (a.height_range.size() == 2)
    bp.height_min = a.height_range[0], bp.height_max = a.height_range[1];
  if (a.age_range.size() == 2) bp.age_min = a.age_range[0], bp.age_max = a.age_range[1];
  if (a.speed_range.size() == 2)
    a.params.tempo.speed_min = a.speed_range[0], a.params.tempo.speed_max = a.speed_range[1];
  std::optional<body::GrowthTables> cdc;
  if (bp.mode == synth::BodySamplingParams::Mode::kRealistic)
    cdc = body::GrowthTables::load(io::resolve_data_dir(a.data) + "/anthropometry/cdc-growth-2000");
  const synth::Split only = synth::parse_split(a.split);
  std::vector<std::string> files;
  for (const auto& f : collect_motion_files(a.motions))
    if (synth::split_of(f) == only) files.push_back(f);
  if (files.empty()) throw Error("no motion files of the " + a.split + " split in --motions");
  std::mt19937_64 rng(a.params.seed);
  std::shuffle(files.begin(), files.end(), rng);
  if (a.max_clips > 0 && int(files.size()) > a.max_clips) files.resize(size_t(a.max_clips));
  std::vector<body::Motion> clips;
  for (const std::string& f : files) {
    retarget::MotionLoadParams lp;
    if (f.find("cmu-iclone") != std::string::npos) retarget::use_tpose_first_frame(lp);
    try {
      clips.push_back(retarget::load_motion(f, lp));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "psp shape-eval: %s skipped: %s\n", f.c_str(), e.what());
    }
  }
  if (clips.empty()) throw Error("shape-eval: no clip could be read");
  const pipeline::ShapeModel model =
      pipeline::load_shape_model(io::resolve_model_dir(a.models), clips[0].fps);
  const eval::ShapeEvalSummary s =
      eval::evaluate_shape(model, clips, a.params, cdc ? &*cdc : nullptr);
  std::printf("%s split, %zu clips, %d bodies (%s mode), realistic noise%s:\n", a.split.c_str(),
              clips.size(), a.params.bodies, a.mode.c_str(),
              a.params.tempo.froude ? ", each body at its natural (Froude) tempo" : "");
  std::printf(
      "| seconds | stature MAE (cm) | under 130 cm | bias (cm) | mean sigma (cm) | within 1 sigma "
      "|\n");
  std::printf("|---|---|---|---|---|---|\n");
  nlohmann::json j;
  for (size_t w = 0; w < a.params.seconds.size(); ++w) {
    std::printf("| %g | %.1f | %.1f | %+.1f | %.1f | %.0f %% |\n", a.params.seconds[w], s.mae_cm[w],
                s.mae_children_cm[w], s.bias_cm[w], s.mean_sigma_cm[w], 100 * s.within_1sigma[w]);
    j["windows"].push_back({{"seconds", a.params.seconds[w]},
                            {"mae_cm", s.mae_cm[w]},
                            {"mae_children_cm", s.mae_children_cm[w]},
                            {"bias_cm", s.bias_cm[w]},
                            {"mean_sigma_cm", s.mean_sigma_cm[w]},
                            {"within_1sigma", s.within_1sigma[w]}});
  }
  for (const auto& r : s.rows)
    j["bodies"].push_back({{"true_m", r.true_m},
                           {"age", r.age},
                           {"sex", std::string(1, r.sex)},
                           {"est_m", r.est_m},
                           {"sigma_m", r.sigma_m}});
  j["split"] = a.split;
  j["mode"] = a.mode;
  j["clips"] = clips.size();
  if (!a.json.empty()) write_text_file(a.json, j.dump(1) + "\n");
  if (!a.plots.empty())
    plot_shape(s, a.params.seconds, a.plots, a.split + " split, " + a.mode + " mode"),
        std::printf("wrote %s/shape_error_vs_stature.png and shape_error_vs_seconds.png\n",
                    a.plots.c_str());
}

}  // namespace

void add_shape_eval(CLI::App& app) {
  auto a = std::make_shared<ShapeEvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "shape-eval", "the stature estimate against the truth on held-out clips (docs/shape.md)");
  cmd->add_option("--motions", a->motions, "motion files, folders or shared-data .tar.xz archives")
      ->required();
  cmd->add_option("--split", a->split, "the clips' split (keep it test: the network never saw it)")
      ->capture_default_str();
  cmd->add_option("--mode", a->mode, "paper or realistic bodies")->capture_default_str();
  cmd->add_option("--height-range", a->height_range, "paper mode: MIN MAX stature in cm")
      ->expected(2);
  cmd->add_option("--age-range", a->age_range, "realistic mode: MIN MAX age")->expected(2);
  cmd->add_option("--bodies", a->params.bodies, "bodies")->capture_default_str();
  cmd->add_option("--speed-range", a->speed_range,
                  "MIN MAX playback speed drawn per clip (default: the clips' own)")
      ->expected(2);
  cmd->add_flag("--froude", a->params.tempo.froude,
                "every body at its natural tempo (x sqrt(template / body hip height): a child "
                "steps faster; on top of --speed-range)");
  cmd->add_option("--seconds", a->params.seconds, "window lengths (ascending)")
      ->capture_default_str();
  cmd->add_option("--seed", a->params.seed, "seed")->capture_default_str();
  cmd->add_option("--max-clips", a->max_clips, "clips drawn from the split (0 = all)")
      ->capture_default_str();
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->add_option("--data", a->data, "data folder (realistic mode: CDC tables)");
  cmd->add_option("--json", a->json, "write every body's estimates");
  cmd->add_option("--plots", a->plots, "write the error plots (against stature, seconds) here");
  cmd->callback([a] { run_shape_eval(*a); });
}

}  // namespace psp::apps
