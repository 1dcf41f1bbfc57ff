// psp shape-fit --data SERIES... --models DIR [--val SERIES] [--seconds ...]: fits the stature
// calibration of the shape estimate (pipeline/shape_estimate.h) on synthesized series of one body
// each (psp synth --series), reading each series' first S seconds for every S; writes
// DIR/shape_calibration.json (or --out) and scores the fit on --val series (docs/shape.md).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "io/data_dir.h"
#include "pipeline/shape_estimate.h"
#include "synth/synth_clip.h"

namespace psp::apps {

namespace {

struct ShapeFitArgs {
  std::vector<std::string> data, val;
  std::string models, out, split = "train", dump, dump_blocks;
  std::vector<double> seconds = {5, 10, 20, 40};
  int max_files = 0;
  // the shipped weighting (docs/shape.md, session 16): segments of 3 s weighted by c^16; the
  // library's default (and an older file's) is off
  pipeline::ShapeCalibration base = [] {
    pipeline::ShapeCalibration c;
    c.segment_s = 3;
    c.segment_power = 16;
    return c;
  }();
};

// where a sample came from, for --dump (studies of other fits)
struct SampleSource {
  std::string folder;
  std::array<float, body::kNumBones> b{};  // the series' body, m
};

// (folder, file) of every series in the folders' split, at most max_files per folder (0: all)
std::vector<std::pair<std::string, std::string>> series_files(
    const std::vector<std::string>& folders, const char* split, int max_files) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const std::string& d : folders) {
    std::vector<std::string> f = synth::synth_files(d, split);
    if (max_files > 0 && int(f.size()) > max_files) f.resize(size_t(max_files));
    for (std::string& x : f) files.emplace_back(d, std::move(x));
  }
  if (files.empty()) throw Error("shape-fit: no series in " + folders[0] + " (" + split + ")");
  return files;
}

// every series' estimate state read at each window length, as fitting samples
std::vector<pipeline::ShapeSample> samples_of(const std::vector<std::string>& folders,
                                              const char* split, const ShapeFitArgs& a,
                                              const pipeline::ShapeModel& m,
                                              std::vector<SampleSource>* sources = nullptr) {
  const auto files = series_files(folders, split, a.max_files);
  std::vector<pipeline::ShapeSample> out;
  Progress bar(std::string("series ") + split, long(files.size()));
  for (const auto& [folder, f] : files) {
    const synth::SynthClip c = synth::load_synth_clip(f);
    const auto est = pipeline::estimates_after(m, c.tgt_imu, a.seconds);
    for (size_t w = 0; w < est.size(); ++w) {
      if (!est[w].informative) continue;
      out.push_back({est[w].features, a.seconds[w], est[w].moving_seconds, c.tgt_height});
      if (sources) sources->push_back({folder, c.tgt_b});
    }
    bar.tick();
  }
  bar.done();
  return out;
}

// every series' energy sums once a second (cumulative, after the warm-up), for studies of other
// ways of weighing the motion (docs/shape.md)
void dump_blocks(const std::vector<std::string>& folders, const char* split, const ShapeFitArgs& a,
                 const pipeline::ShapeModel& m, std::string& csv) {
  const int per_s = int(std::lround(m.fps));
  const auto files = series_files(folders, split, a.max_files);
  Progress bar(std::string("series ") + split, long(files.size()));
  for (size_t k = 0; k < files.size(); ++k) {
    const synth::SynthClip c = synth::load_synth_clip(files[k].second);
    pipeline::ShapeState s = pipeline::make_shape_state(m);
    for (size_t t = 0; t < c.tgt_imu.size(); ++t) {
      pipeline::shape_step(m, s, c.tgt_imu[t]);
      if ((t + 1) % size_t(per_s)) continue;
      csv += fmt::format("{},{},{},{},{},{},{}", split, files[k].first, k, c.tgt_height,
                         (t + 1) / per_s, double(s.moving_frames) / m.fps, fmt::join(s.e_mm, ","));
      for (const auto& n : s.kin)
        csv += fmt::format(",{},{}", fmt::join(n.e_pp, ","), fmt::join(n.e_mp, ","));
      csv += "\n";
    }
    bar.tick();
  }
  bar.done();
}

void report(const char* what, const std::vector<pipeline::ShapeSample>& samples,
            const pipeline::ShapeModel& m, const std::vector<double>& seconds) {
  std::printf(
      "%s: | seconds read | moving (mean) | samples | stature MAE (cm) | under 130 cm | "
      "mean sigma (cm) | within 1 sigma |\n|---|---|---|---|---|---|---|\n",
      what);
  for (double window : seconds) {
    double mae = 0, child = 0, sig = 0, within = 0, moving = 0;
    int n = 0, nc = 0;
    for (const auto& s : samples) {
      if (s.window_s != window) continue;
      double sl = 0;
      const double h = std::exp(pipeline::log_stature(m.cal, s.features, s.moving_seconds, &sl));
      const double err = std::abs(h - s.height_m) * 100, sigma = 100 * h * sl;
      mae += err, sig += sigma, within += err <= sigma, moving += s.moving_seconds, ++n;
      if (s.height_m < 1.30) child += err, ++nc;
    }
    if (!n) continue;
    std::printf("| %g | %.1f | %d | %.1f | %.1f | %.1f | %.0f %% |\n", window, moving / n, n,
                mae / n, nc ? child / nc : NAN, sig / n, 100 * within / n);
  }
}

void run_shape_fit(const ShapeFitArgs& a) {
  const std::string dir = io::resolve_model_dir(a.models);
  const std::string out =
      a.out.empty() ? (std::filesystem::path(dir) / "shape_calibration.json").string() : a.out;
  pipeline::ShapeCalibration base = a.base;
  for (const std::string& name : base.networks) {
    // a network trained on band-passed targets fixes the band (NAME.json): compared in it
    const std::array<double, 2> b = pipeline::kin_target_band(dir, name);
    if (b[0] > 0 && (b[0] != base.band_low_hz || b[1] != base.band_high_hz)) {
      base.band_low_hz = b[0];
      base.band_high_hz = b[1];
      std::fprintf(stderr, "shape-fit: %s predicts the band %g-%g Hz: compared there\n",
                   name.c_str(), b[0], b[1]);
    }
  }
  if (!a.dump_blocks.empty()) base.segment_s = 0;  // the plain sums: any weighting is the study's
  pipeline::ShapeModel m = pipeline::load_shape_model(dir, base, 60);
  if (!a.dump_blocks.empty()) {
    std::string csv = "set,folder,series,height_m,second,moving_s,mm0,mm1,mm2,mm3,mm4";
    for (size_t n = 0; n < pipeline::shape_sources(m); ++n)
      for (const char* q : {"pp", "mp"})
        for (int i = 0; i < pipeline::kLeafImus; ++i) csv += fmt::format(",{}{}_{}", q, n, i);
    csv += "\n";
    dump_blocks(a.data, a.split.c_str(), a, m, csv);
    if (!a.val.empty()) dump_blocks(a.val, "val", a, m, csv);
    write_text_file(a.dump_blocks, csv);
    const long n = long(std::count(csv.begin(), csv.end(), '\n')) - 1;
    std::printf("wrote %s (%ld rows: series x seconds)\n", a.dump_blocks.c_str(), n);
    return;
  }
  std::vector<SampleSource> train_src, val_src;
  const auto train = samples_of(a.data, a.split.c_str(), a, m, &train_src);
  pipeline::ShapeCalibration c = pipeline::fit_shape_calibration(train, base);
  c.fitted_on = fmt::format("psp shape-fit: {} samples of {} ({} split), windows {}", train.size(),
                            fmt::join(a.data, " "), a.split, fmt::join(a.seconds, " "));
  m.cal = c;
  for (const auto& r : c.rows)
    std::printf("fit after %.1f s of motion: ln h = %.4f + [%s] . features, sigma(ln h) %.4f\n",
                r.moving_s, r.c0, fmt::format("{:.4f}", fmt::join(r.w, ", ")).c_str(), r.sigma_log);
  report("train", train, m, a.seconds);
  std::vector<pipeline::ShapeSample> val;
  if (!a.val.empty()) report("val", val = samples_of(a.val, "val", a, m, &val_src), m, a.seconds);
  pipeline::write_shape_calibration(c, out);
  std::printf("wrote %s\n", out.c_str());
  if (!a.dump.empty()) {  // every sample's features, for studies of other fits
    std::string csv = "set,folder,window_s,moving_s,height_m";
    for (int i = 0; i < pipeline::kShapeFeatures; ++i) csv += fmt::format(",f{}", i);
    for (int i = 0; i < body::kNumBones; ++i) csv += fmt::format(",b{}", i);
    csv += "\n";
    auto rows = [&](const char* set, const std::vector<pipeline::ShapeSample>& v,
                    const std::vector<SampleSource>& src) {
      for (size_t i = 0; i < v.size(); ++i)
        csv += fmt::format("{},{},{},{},{},{},{}\n", set, src[i].folder, v[i].window_s,
                           v[i].moving_seconds, v[i].height_m, fmt::join(v[i].features, ","),
                           fmt::join(src[i].b, ","));
    };
    rows("train", train, train_src);
    if (!a.val.empty()) rows("val", val, val_src);
    write_text_file(a.dump, csv);
  }
}

}  // namespace

void add_shape_fit(CLI::App& app) {
  auto a = std::make_shared<ShapeFitArgs>();
  CLI::App* cmd = app.add_subcommand(
      "shape-fit", "fit the stature calibration on psp synth --series data (docs/shape.md)");
  cmd->add_option("--data", a->data, "psp synth --series folders (the train split)")->required();
  cmd->add_option("--val", a->val, "series folders of the val split, to score the fit");
  cmd->add_option("--models", a->models, "folder with kin.npz (default: the shipped models/)");
  cmd->add_option("--out", a->out, "calibration file (default: MODELS/shape_calibration.json)");
  cmd->add_option("--seconds", a->seconds, "window lengths read from every series (ascending)")
      ->capture_default_str();
  cmd->add_option("--nets", a->base.networks,
                  "the kinematic networks (MODELS/NAME.npz) whose features are averaged")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--dump", a->dump, "write every sample's features (train and val) as CSV");
  cmd->add_option("--dump-blocks", a->dump_blocks,
                  "only write every series' unweighted energy sums once a second as CSV (no fit)");
  cmd->add_option("--max-files", a->max_files, "series per folder at most (0 = all)")
      ->capture_default_str();
  cmd->add_option("--band", a->base.band_high_hz, "upper edge of the compared band, Hz")
      ->capture_default_str();
  cmd->add_option("--band-low", a->base.band_low_hz, "lower edge, Hz")->capture_default_str();
  cmd->add_option("--segment", a->base.segment_s,
                  "segments of S s weighted by the prediction's correlation (0: every frame alike)")
      ->capture_default_str();
  cmd->add_option("--segment-power", a->base.segment_power,
                  "a segment's weight: max(0, correlation)^P")
      ->capture_default_str();
  cmd->add_flag("--mirror", a->base.mirror,
                "every network also on the mirrored signals: twice the feature sources, averaged");
  cmd->callback([a] { run_shape_fit(*a); });
}

}  // namespace psp::apps
