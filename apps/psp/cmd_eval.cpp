// psp eval --data DIR...: every method (pip, pnp, pnp+r, psp; optionally without physics) on
// `psp synth` folders, scored on each sequence's own body: Table-1/2-style markdown on stdout,
// JSON keyed by method name (one number per metric) and CSV.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "apps/psp/commands.h"
#include "body/mpfb2.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "eval/figures.h"
#include "eval/track_eval.h"
#include "io/csv_field.h"
#include "io/data_dir.h"
#include "nn/fast_net.h"
#include "physics/optimizer.h"
#include "pipeline/shape_estimate.h"
#include "render/plot.h"
#include "synth/synth_clip.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct EvalArgs {
  std::vector<std::string> data;
  std::string models, methods = "pip,pnp,pnp+r,psp", json, csv, plots, per_clip, roots;
  bool no_physics = false, with_no_physics = false, no_vertex = false;
  std::string mirror;  // --mirror-average on | off; empty: each method's own
  std::string data_dir;
  int max_clips = 0;
  std::string track_body = "true";  // true | sensors: what the tracker is told of the wearer
  double stature_error_cm = 0;      // added to the stature the tracker is told
  std::string oracle;               // stages given the truth (diagnosis): pose,velocity,contact
  std::string physics_set;          // optimizer parameters name=value,... (tuning studies)
};

struct Group {
  std::string name;
  std::vector<synth::SynthClip> clips;
  std::vector<body::BodySpec> bodies;
  double hmin = 1e9, hmax = 0;
};

Group load_group(const std::string& dir, int max_clips) {
  Group g;
  g.name = fs::path(dir).filename().string();
  if (g.name.empty()) g.name = fs::path(dir).parent_path().filename().string();
  const auto bodies = eval::manifest_bodies(dir);
  std::vector<std::string> rel;
  for (const auto& [k, v] : bodies) rel.push_back(k);
  if (max_clips > 0 && int(rel.size()) > max_clips) {  // a spread subset
    std::vector<std::string> pick;
    for (int i = 0; i < max_clips; ++i)
      pick.push_back(rel[size_t(i) * rel.size() / size_t(max_clips)]);
    rel = pick;
  }
  std::vector<std::string> paths;
  for (const auto& r : rel) {
    paths.push_back((fs::path(dir) / r).string());
    g.bodies.push_back(bodies.at(r));
    g.hmin = std::min(g.hmin, g.bodies.back().height_m);
    g.hmax = std::max(g.hmax, g.bodies.back().height_m);
  }
  g.clips = synth::load_synth_clips(paths, g.name);
  if (g.clips.empty()) throw Error(dir + ": no sequences in its manifest");
  return g;
}

// --track-body sensors: each clip's stature estimated from its own signals (a short clip: the
// pessimistic case, docs/shape.md), the template scaled to it; --stature-error: a wrong stature
std::vector<body::BodySpec> told_bodies(const EvalArgs& a, const Group& g) {
  if (a.track_body != "true" && a.track_body != "sensors" && a.track_body != "template")
    throw Error("--track-body: true, sensors or template expected, got '" + a.track_body + "'");
  std::vector<body::BodySpec> told = g.bodies;
  if (a.track_body == "template") {  // every wearer tracked as the adult template (PNP's view)
    for (body::BodySpec& b : told) b = body::BodySpec{};
    return told;
  }
  if (a.track_body == "true" && a.stature_error_cm == 0) return told;
  std::optional<pipeline::ShapeModel> shape;
  if (a.track_body == "sensors")
    shape = pipeline::load_shape_model(io::resolve_model_dir(a.models), g.clips[0].fps);
  double abs_err = 0;
  for (size_t i = 0; i < told.size(); ++i) {
    const double h =
        shape ? pipeline::estimate_stature(*shape, g.clips[i].tgt_imu).height_m : told[i].height_m;
    abs_err += std::abs(h - g.bodies[i].height_m);
    told[i] = {h + a.stature_error_cm / 100, -1, g.bodies[i].sex};  // the template scaled
  }
  std::fprintf(stderr,
               "psp eval: %s: tracked on the template scaled to %s (mean |error| %.1f cm)\n",
               g.name.c_str(), shape ? "the stature from the sensors" : "the true stature",
               abs_err / double(told.size()) * 100 + (shape ? 0 : std::abs(a.stature_error_cm)));
  return told;
}

nlohmann::json score_json(const eval::TrackScore& s) {
  nlohmann::json w = nlohmann::json::array();
  for (double e : s.translation.error_m) w.push_back(e);
  return {{"sip_deg", s.pose.sip_deg},
          {"vertex_cm",
           s.pose.vertex_cm >= 0 ? nlohmann::json(s.pose.vertex_cm) : nlohmann::json(nullptr)},
          {"angle_deg", s.pose.angle_deg},
          {"joint_cm", s.pose.joint_cm},
          {"jitter_kms3", s.pose.jitter_kms3},
          {"translation_cm_per_m", s.translation.per_metre * 100},
          {"translation_along_cm_per_m", s.translation.along_per_metre * 100},
          {"translation_across_cm_per_m", s.translation.across_per_metre * 100},
          {"translation_error_m_at_1_to_7m", w},
          {"sequences", s.sequences},
          {"frames", s.pose.frames},
          {"us_per_frame", s.us_per_frame},
          {"contact_onsets", s.contact.onsets},
          {"contact_onsets_matched", s.contact.matched},
          {"contact_onset_lag_median_ms", s.contact.median_ms()},
          {"contact_onset_lag_mean_ms", s.contact.mean_ms()},
          {"nonfinite_inputs", s.nonfinite},
          {"physics_fallbacks", s.physics_fallbacks}};
}

// --roots: one row per frame, the tracked root beside the clip's true one
void write_roots(std::ostringstream& out, const std::string& group, const std::string& method,
                 const synth::SynthClip& clip, const std::vector<Vec3>& root_w) {
  const std::string head = fmt::format("{},{},{}", io::csv_field(group), io::csv_field(method),
                                       io::csv_field(fs::path(clip.path).filename().string()));
  for (size_t t = 0; t < root_w.size() && t < clip.tgt_trans.size(); ++t)
    out << fmt::format("{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n", head, t, root_w[t].x(),
                       root_w[t].y(), root_w[t].z(), clip.tgt_trans[t].x(), clip.tgt_trans[t].y(),
                       clip.tgt_trans[t].z());
}

// joint and SIP error against stature, 10 cm bins, one line per method
void plot_against_height(
    const std::map<std::string, std::vector<std::pair<double, eval::PoseErrors>>>& data,
    const std::string& dir) {
  fs::create_directories(dir);
  const double colours[][3] = {{0.85, 0.37, 0.0}, {0.0, 0.45, 0.70}, {0.8, 0.6, 0.7},
                               {0.0, 0.62, 0.45}, {0.9, 0.6, 0.0},   {0.35, 0.7, 0.9},
                               {0.5, 0.5, 0.5},   {0.0, 0.0, 0.0}};
  for (int metric = 0; metric < 2; ++metric) {
    std::vector<render::Series> series;
    size_t c = 0;
    for (const auto& [name, v] : data) {
      std::map<int, std::pair<double, int>> bins;  // 10 cm bin -> (sum, count)
      for (const auto& [h, e] : v) {
        auto& b = bins[int(std::floor(h * 10))];
        b.first += metric ? e.sip_deg : e.joint_cm;
        ++b.second;
      }
      render::Series s;
      s.label = name;
      for (const auto& [bin, sc] : bins) {
        s.x.push_back((bin + 0.5) * 10);
        s.y.push_back(sc.first / sc.second);
      }
      s.r = colours[c % 8][0], s.g = colours[c % 8][1], s.b = colours[c % 8][2];
      ++c;
      if (!s.x.empty()) series.push_back(s);
    }
    if (series.empty()) return;
    render::PlotParams p;
    p.title = metric ? "SIP error against stature" : "joint position error against stature";
    p.x_label = "stature (cm, 10 cm bins)";
    p.y_label = metric ? "SIP error (deg)" : "joint error (cm)";
    render::plot_png(
        series, (fs::path(dir) / (metric ? "sip_vs_height.png" : "joint_vs_height.png")).string(),
        p);
  }
}

void run_eval(const EvalArgs& a) {
  const std::string models = io::resolve_model_dir(a.models);
  const eval::OracleStages oracle = eval::parse_oracle(a.oracle);  // before any work: bad words
  std::vector<std::pair<std::string, pipeline::TrackerParams>> methods;
  std::stringstream ms(a.methods);
  for (std::string m; std::getline(ms, m, ',');) {
    pipeline::TrackerParams p;
    p.method = pipeline::parse_method(m);
    p.physics = !a.no_physics;
    if (!a.mirror.empty()) p.mirror_average = a.mirror == "on";
    if (!a.physics_set.empty()) {  // on top of the method's own
      p.optimizer = pipeline::optimizer_params(p.method);
      physics::set_optimizer_params(*p.optimizer, a.physics_set);
    }
    methods.push_back({m + (a.no_physics ? " (no physics)" : ""), p});
    if (a.with_no_physics && !a.no_physics) {
      p.physics = false;
      methods.push_back({m + " (no physics)", p});
    }
  }
  if (oracle.any())
    for (auto& m : methods) m.first += " [true " + a.oracle + "]";
  if (!a.physics_set.empty())
    for (auto& m : methods) m.first += " [" + a.physics_set + "]";
  if (!a.mirror.empty())
    for (auto& m : methods) m.first += " [mirror " + a.mirror + "]";
  // the vertex error needs the MPFB2 mesh (../shared/data); without it that column stays empty
  std::shared_ptr<const body::Mpfb2Assets> assets;
  if (!a.no_vertex) {
    try {
      assets = body::Mpfb2Assets::load(io::resolve_data_dir(a.data_dir) + "/body/mpfb2");
    } catch (const Error& e) {
      std::fprintf(stderr, "psp eval: no vertex error (%s)\n", e.what());
    }
  }
  nlohmann::json all;
  std::map<std::string, std::vector<std::pair<double, eval::PoseErrors>>>
      by_height;  // method -> (height, errors)
  std::ostringstream md, csv, clip_csv, roots_csv;
  roots_csv << "group,method,clip,frame,x_m,y_m,z_m,true_x_m,true_y_m,true_z_m\n";
  clip_csv << "group,method,clip,height_m,frames,travelled_m,translation_cm_per_m,sip_deg,"
              "joint_cm,along_cm_per_m,across_cm_per_m\n";
  csv << "group,method,sip_deg,angle_deg,joint_cm,jitter_kms3,translation_cm_per_m,sequences,"
         "frames,us_per_frame\n";
  synth::SynthClip fig3;  // the smallest body's clip, for paper Fig. 3
  for (const std::string& dir : a.data) {
    const Group g = load_group(dir, a.max_clips);
    for (const auto& c : g.clips)
      if (fig3.path.empty() || c.tgt_height < fig3.tgt_height) fig3 = c;
    md << fmt::format("\n### {} ({} sequences, bodies {:.0f}-{:.0f} cm)\n\n", g.name,
                      g.clips.size(), g.hmin * 100, g.hmax * 100)
       << "| method | SIP err (deg) | angular err (deg) | joint err (cm) | vertex err (cm) | "
          "jitter (km/s^3) | translation (cm/m) | contact lag (ms) |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    const std::vector<body::BodySpec> told = told_bodies(a, g);
    for (const auto& [name, p] : methods) {
      const eval::TrackScore s = eval::score_tracker(
          models, p, g.clips, g.bodies, {true, 2, assets.get(), &told, oracle, !a.roots.empty()});
      md << fmt::format(
          "| {} | {:.2f} | {:.2f} | {:.2f} | {} | {:.3f} | {:.1f} | {:.0f} ({}/{}) |\n", name,
          s.pose.sip_deg, s.pose.angle_deg, s.pose.joint_cm,
          s.pose.vertex_cm >= 0 ? fmt::format("{:.2f}", s.pose.vertex_cm) : "-", s.pose.jitter_kms3,
          s.translation.per_metre * 100, s.contact.median_ms(), s.contact.matched,
          s.contact.onsets);
      csv << fmt::format("{},{},{:.4f},{:.4f},{:.4f},{:.5f},{:.3f},{},{},{:.1f}\n",
                         io::csv_field(g.name), io::csv_field(name), s.pose.sip_deg,
                         s.pose.angle_deg, s.pose.joint_cm, s.pose.jitter_kms3,
                         s.translation.per_metre * 100, s.sequences, s.pose.frames, s.us_per_frame);
      for (size_t i = 0; i < s.per_sequence.size(); ++i) {
        by_height[name].push_back({g.bodies[i].height_m, s.per_sequence[i]});
        const eval::TranslationErrors& t = s.per_sequence_translation[i];
        const bool has_pairs = t.pairs[0] > 0;  // under 1 m travelled: no translation error
        auto cm = [has_pairs](double v) { return has_pairs ? fmt::format("{:.2f}", v * 100) : ""; };
        clip_csv << fmt::format(
            "{},{},{},{:.3f},{},{:.2f},{},{:.3f},{:.3f},{},{}\n", io::csv_field(g.name),
            io::csv_field(name), io::csv_field(fs::path(g.clips[i].path).filename().string()),
            g.bodies[i].height_m, s.per_sequence[i].frames, t.travelled_m, cm(t.per_metre),
            s.per_sequence[i].sip_deg, s.per_sequence[i].joint_cm, cm(t.along_per_metre),
            cm(t.across_per_metre));
      }
      for (size_t i = 0; i < s.per_sequence_root_w.size(); ++i)
        write_roots(roots_csv, g.name, name, g.clips[i], s.per_sequence_root_w[i]);
      nlohmann::json j = score_json(s);
      if (a.data.size() == 1)
        all[name] = j;
      else
        all[g.name][name] = j;
    }
  }
  std::printf("%s\n", md.str().c_str());
  if (!a.json.empty()) write_text_file(a.json, all.dump(2) + "\n");
  if (!a.csv.empty()) write_text_file(a.csv, csv.str());
  if (!a.per_clip.empty()) write_text_file(a.per_clip, clip_csv.str());
  if (!a.roots.empty()) write_text_file(a.roots, roots_csv.str());
  if (!a.plots.empty()) {
    plot_against_height(by_height, a.plots);
    if (!fig3.path.empty()) {
      eval::plot_fig3(nn::load_fast_net(models + "/ra.npz"), fig3,
                      (fs::path(a.plots) / "fig3_pelvis_acc.png").string());
    }
  }
}

}  // namespace

void add_eval(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "score the tracker's methods on psp synth folders (paper Tables 1, 2)");
  cmd->add_option("--data", a->data,
                  "psp synth output folders (with manifest.json); one table each")
      ->required();
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->add_option("--methods", a->methods, "comma list of pip, pnp, pnp+r, psp")
      ->capture_default_str();
  cmd->add_flag("--no-physics", a->no_physics, "every method without the physics optimizer");
  cmd->add_option("--mirror-average", a->mirror,
                  "on | off for every method: the networks also on the mirrored signals, the pose "
                  "averaged (default: each method's own, psp on, the baselines off)")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->add_flag("--ablations", a->with_no_physics, "also each method without physics");
  cmd->add_flag("--no-vertex", a->no_vertex,
                "skip the vertex error (it needs the MPFB2 mesh from the data folder)");
  cmd->add_option("--data-dir", a->data_dir,
                  "shared data folder for the MPFB2 mesh (default ../shared/data)");
  cmd->add_option("--max-clips", a->max_clips,
                  "a spread subset of N sequences per folder (0 = all)")
      ->capture_default_str();
  cmd->add_option("--json", a->json,
                  "write the scores (keyed by method; by folder then method for several)");
  cmd->add_option("--csv", a->csv, "write the scores as CSV");
  cmd->add_option("--per-clip", a->per_clip,
                  "write every clip's scores as CSV (translation empty under 1 m travelled)");
  cmd->add_option("--roots", a->roots,
                  "write every clip's tracked and true root position per frame as CSV "
                  "(world frame, m; diagnosis of the translation)");
  cmd->add_option("--track-body", a->track_body,
                  "what the tracker is told of each wearer: true (the body), sensors (the "
                  "stature estimated from the clip's own signals, docs/shape.md) or template (the "
                  "adult template for everyone); scores stay on the true body")
      ->capture_default_str();
  cmd->add_option("--stature-error", a->stature_error_cm,
                  "cm added to the stature the tracker is told (the template scaled to it)");
  cmd->add_option("--physics-set", a->physics_set,
                  "physics optimizer parameters for every method, name=value,... on top of "
                  "the method's own (tuning studies; the names of physics/optimizer.h "
                  "OptimizerParams)");
  cmd->add_option(
      "--oracle", a->oracle,
      "diagnosis: the truth in place of these stages' output, comma list of acc (R_a's), pose, "
      "velocity, contact (how much of the error each causes; docs/tracker.md)");
  cmd->add_option("--plots", a->plots,
                  "write joint / SIP error against stature (PNG) into this folder");
  cmd->callback([a] { run_eval(*a); });
}

}  // namespace psp::apps
