// psp synth: training / evaluation data from motion capture on sampled bodies. One .npz per
// (clip, body) under OUT/<split>/, plus OUT/manifest.json (docs/synth.md).
#include <fmt/format.h>
#include <fnmatch.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <thread>

#include "apps/psp/commands.h"
#include "apps/psp/motion_options.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "io/data_dir.h"
#include "io/smpl_npz.h"
#include "retarget/motion_file.h"
#include "synth/augment.h"
#include "synth/dataset.h"
#include "synth/split.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDatasetVersion = "psp-synth-1";

struct SynthArgs {
  std::vector<std::string> motions;
  std::vector<std::string> clips;    // file-name globs (none: every file)
  std::vector<std::string> exclude;  // file-name globs left out (held-out trials)
  std::string out, mode = "paper", noise = "clean", split, shard, data;
  int bodies = 4, threads = 2;
  std::uint64_t seed = 1;
  double source_fps = 0;
  std::vector<double> height_range, age_range;
  bool tpose_first = false;
  bool mirror = false;              // add a mirrored copy of every sequence
  std::vector<double> speed_range;  // playback speed drawn per sequence
  bool random_heading = false;
  bool froude = false;  // tempo scaled to the body (synth::froude_speed)
  double series = 0;    // > 0: --bodies series of one body each doing clips for this many seconds
};

bool matches_any(const std::string& file, const std::vector<std::string>& globs) {
  const std::string name = fs::path(file).filename().string();
  for (const std::string& g : globs)
    if (fnmatch(g.c_str(), name.c_str(), 0) == 0) return true;
  return false;
}

// --clips / --exclude: a file is kept when its name matches one of the --clips globs (all when
// none is given) and none of the --exclude ones
bool selected(const std::string& file, const SynthArgs& a) {
  return (a.clips.empty() || matches_any(file, a.clips)) && !matches_any(file, a.exclude);
}

std::pair<int, int> parse_shard(const std::string& s) {
  if (s.empty()) return {0, 1};
  const size_t slash = s.find('/');
  try {
    const int i = std::stoi(s.substr(0, slash)), n = std::stoi(s.substr(slash + 1));
    if (slash != std::string::npos && n >= 1 && i >= 0 && i < n) return {i, n};
  } catch (const std::exception&) {
  }
  throw Error("--shard: expected i/n with 0 <= i < n, got '" + s + "'");
}

// A folder holds one synthesis: a manifest with other arguments, or npz files without a manifest,
// mean another run (perhaps a killed one), whose files training would read mixed with ours (issue
// 16). The manifest is written first, marked incomplete, so an interrupted run is recognised.
void claim_folder(const std::string& out, const std::string& manifest_path,
                  const nlohmann::json& args) {
  std::error_code ec;
  if (fs::exists(manifest_path, ec)) {
    nlohmann::json old;
    try {
      old = nlohmann::json::parse(TextFile::load(manifest_path).content());
    } catch (const nlohmann::json::exception& e) {
      throw Error(manifest_path + ": not valid JSON (" + e.what() +
                  "); synthesize into a new folder");
    }
    if (old.value("args", nlohmann::json()) != args)
      throw Error(out + ": holds a synthesis with other arguments (" + manifest_path +
                  "); use a new folder or delete it");
  } else {
    for (const auto& e : fs::recursive_directory_iterator(out, ec))
      if (e.path().extension() == ".npz")
        throw Error(out + ": holds npz files without a manifest (" + e.path().string() +
                    ": an interrupted run?); use a new folder or delete it");
  }
  nlohmann::json m;
  m["version"] = kDatasetVersion;
  m["args"] = args;
  m["complete"] = false;
  write_text_file(manifest_path, m.dump(1) + "\n");
}

struct ItemResult {
  nlohmann::json entries = nlohmann::json::array();
  double seconds_of_motion = 0;
  long bytes = 0;
  std::string error;
};

void run_synth(const SynthArgs& a) {
  synth::BodySamplingParams bp;
  bp.mode = a.mode == "paper" ? synth::BodySamplingParams::Mode::kPaper
            : a.mode == "realistic"
                ? synth::BodySamplingParams::Mode::kRealistic
                : throw Error("--mode: expected paper or realistic, got '" + a.mode + "'");
  if (a.noise != "clean" && a.noise != "realistic")
    throw Error("--noise: expected clean or realistic, got '" + a.noise + "'");
  if (!a.height_range.empty()) {
    if (a.height_range.size() != 2) throw Error("--height-range takes MIN MAX (cm)");
    bp.height_min = a.height_range[0];
    bp.height_max = a.height_range[1];
  }
  if (!a.age_range.empty()) {
    if (a.age_range.size() != 2) throw Error("--age-range takes MIN MAX (years)");
    bp.age_min = a.age_range[0];
    bp.age_max = a.age_range[1];
  }
  std::string err;
  if (!bp.validate(&err)) throw Error(err);
  synth::AugmentDraw draw;
  if (!a.speed_range.empty()) {
    if (a.speed_range.size() != 2) throw Error("--speed-range takes MIN MAX (e.g. 0.8 1.25)");
    draw.speed_min = a.speed_range[0];
    draw.speed_max = a.speed_range[1];
  }
  draw.random_heading = a.random_heading;
  draw.froude = a.froude;
  if (!draw.validate(&err)) throw Error("--speed-range: " + err);
  std::optional<body::GrowthTables> cdc;
  if (bp.mode == synth::BodySamplingParams::Mode::kRealistic)
    cdc = body::GrowthTables::load(io::resolve_data_dir(a.data) + "/anthropometry/cdc-growth-2000");
  const std::optional<synth::Split> only =
      a.split.empty() ? std::nullopt : std::optional(synth::parse_split(a.split));
  const auto [shard_i, shard_n] = parse_shard(a.shard);

  std::vector<std::string> files;
  for (const auto& f : collect_motion_files(a.motions))
    if ((!only || synth::split_of(f) == *only) && selected(f, a)) files.push_back(f);
  std::vector<std::string> mine;
  for (size_t i = 0; i < files.size(); ++i)
    if (int(i % size_t(shard_n)) == shard_i) mine.push_back(files[i]);
  if (mine.empty())
    throw Error(
        "no motion files to synthesise (check --motions, --split, --clips, --exclude and --shard)");
  fs::create_directories(a.out);
  nlohmann::json args = {{"mode", a.mode},
                         {"noise", a.noise},
                         {"bodies", a.bodies},
                         {"seed", a.seed},
                         {"split", a.split},
                         {"shard", a.shard},
                         {"motions", a.motions},
                         {"mirror", a.mirror},
                         {"speed_range", {draw.speed_min, draw.speed_max}},
                         {"random_heading", a.random_heading}};
  if (a.froude) args["froude"] = true;            // absent otherwise: older folders stay valid
  if (!a.clips.empty()) args["clips"] = a.clips;  // likewise
  if (!a.exclude.empty()) args["exclude"] = a.exclude;
  if (a.series > 0) args["series"] = a.series;  // absent otherwise: older folders stay valid
  if (a.series > 0 && (a.split.empty() || a.mirror))
    throw Error("--series: needs --split (the series' clips are of one split) and no --mirror");
  const std::string mpath =
      (fs::path(a.out) / (a.shard.empty()
                              ? "manifest.json"
                              : fmt::format("manifest-{}-of-{}.json", shard_i, shard_n)))
          .string();
  claim_folder(a.out, mpath, args);

  // an item: a clip (all its bodies), or with --series one body's series
  const size_t items = a.series > 0 ? size_t(a.bodies) : mine.size();
  std::vector<ItemResult> results(items);
  std::atomic<size_t> next{0};
  std::mutex mu;
  const int per_clip = a.series > 0 ? 1 : a.bodies * (a.mirror ? 2 : 1);
  Progress bar("synth", long(items * size_t(per_clip)));
  // series j: one body (seeded by j) does clips of a seeded order, each at most once, until
  // --series seconds; the sequences joined (synth::concat_sequences)
  auto synth_series = [&](size_t j, ItemResult& r) {
    const std::uint64_t seed = a.seed * 7919 + 104729 * (j + 1);
    const synth::SampledBody b = synth::sample_body(bp, seed, 0, cdc ? &*cdc : nullptr);
    std::vector<size_t> order(mine.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::mt19937_64 rng(seed);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<std::vector<io::NpyArray>> parts;
    nlohmann::json sources = nlohmann::json::array();
    double seconds = 0;
    long frames = 0;
    for (size_t k = 0; k < order.size() && seconds < a.series; ++k) {
      const std::string& file = mine[order[k]];
      retarget::MotionLoadParams lp;
      lp.source_fps = a.source_fps;
      if (a.tpose_first || file.find("cmu-iclone") != std::string::npos)
        retarget::use_tpose_first_frame(lp);
      body::Motion gt;
      try {
        gt = retarget::load_motion(file, lp);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        std::fprintf(stderr, "psp synth: series %zu: %s skipped: %s\n", j, file.c_str(), e.what());
        continue;
      }
      if (gt.n_frames() < 2) continue;
      synth::SequenceParams sp;
      sp.realistic_noise = a.noise == "realistic";
      sp.seed = seed + std::uint64_t(k + 1) * 15485863;
      const synth::AugmentParams aug = synth::draw_augment(draw, sp.seed, false, b.shape);
      const body::Motion motion = aug.identity() ? gt : synth::augment(gt, aug);
      synth::SequenceInfo info;
      parts.push_back(synth::make_sequence(motion, b, sp, &info));
      seconds += motion.duration();
      frames += info.frames;
      sources.push_back(fs::path(file).filename().string());
    }
    if (parts.empty()) throw Error("series " + std::to_string(j) + ": no clip could be read");
    const fs::path dir = fs::path(a.out) / a.split;
    fs::create_directories(dir);
    const fs::path npz = dir / fmt::format("series_{:05d}.npz", j);
    io::write_npz(npz.string(), synth::concat_sequences(parts));
    r.bytes += long(fs::file_size(npz));
    r.seconds_of_motion += seconds;
    r.entries.push_back({{"npz", fs::relative(npz, a.out).string()},
                         {"sources", sources},
                         {"split", a.split},
                         {"body", b.describe()},
                         {"height_m", b.shape.height},
                         {"age", b.age},
                         {"sex", std::string(1, b.sex)},
                         {"scale", b.scale},
                         {"frames", frames},
                         {"seed", seed}});
    std::lock_guard<std::mutex> lock(mu);
    bar.tick(1, fmt::format("series {} ({:.0f} s, {} clips)", j, seconds, parts.size()));
  };
  const auto t0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (size_t i; (i = next++) < items;) {
      ItemResult& r = results[i];
      if (a.series > 0) {
        try {
          synth_series(i, r);
        } catch (const std::exception& e) {
          r.error = "series " + std::to_string(i) + ": " + e.what();
          std::lock_guard<std::mutex> lock(mu);
          bar.tick(1);
        }
        continue;
      }
      const std::string& file = mine[i];
      try {
        retarget::MotionLoadParams lp;
        lp.source_fps = a.source_fps;
        if (a.tpose_first || file.find("cmu-iclone") != std::string::npos)
          retarget::use_tpose_first_frame(lp);
        const body::Motion gt = retarget::load_motion(file, lp);
        const synth::Split sp = synth::split_of(file);
        const fs::path dir = fs::path(a.out) / synth::split_name(sp);
        fs::create_directories(dir);
        const std::uint64_t file_seed =
            a.seed * 7919 + std::hash<std::string>{}(fs::path(file).filename().string());
        for (int k = 0; k < a.bodies; ++k) {
          const synth::SampledBody b = synth::sample_body(bp, file_seed, k, cdc ? &*cdc : nullptr);
          for (int mirrored = 0; mirrored <= int(a.mirror); ++mirrored) {
            synth::SequenceParams sp_params;
            sp_params.realistic_noise = a.noise == "realistic";
            sp_params.seed =
                file_seed + std::uint64_t(k) * 104729 + std::uint64_t(mirrored) * 15485863;
            const synth::AugmentParams aug =
                synth::draw_augment(draw, sp_params.seed, mirrored != 0, b.shape);
            const body::Motion motion = aug.identity() ? gt : synth::augment(gt, aug);
            synth::SequenceInfo info;
            const auto arrays = synth::make_sequence(motion, b, sp_params, &info);
            const fs::path npz = dir / fmt::format("{}__b{}{}.npz", fs::path(file).stem().string(),
                                                   k, mirrored ? "m" : "");
            io::write_npz(npz.string(), arrays);
            r.bytes += long(fs::file_size(npz));
            r.seconds_of_motion += motion.duration();
            r.entries.push_back({{"npz", fs::relative(npz, a.out).string()},
                                 {"source", file},
                                 {"split", synth::split_name(sp)},
                                 {"body", b.describe()},
                                 {"height_m", b.shape.height},
                                 {"age", b.age},
                                 {"sex", std::string(1, b.sex)},
                                 {"scale", b.scale},
                                 {"frames", info.frames},
                                 {"seed", sp_params.seed},
                                 {"augment", aug.describe()},
                                 {"contact_fraction", info.contact_fraction},
                                 {"lifted_frames", info.lifted_frames},
                                 {"filter_resets", info.filter_resets}});
            std::lock_guard<std::mutex> lock(mu);
            bar.tick(1, fs::path(file).filename().string());
          }
        }
      } catch (const std::exception& e) {
        r.error = file + ": " + e.what();
        std::lock_guard<std::mutex> lock(mu);
        bar.tick(per_clip);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, a.threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  bar.done();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json manifest;
  manifest["version"] = kDatasetVersion;
  manifest["args"] = args;
  manifest["complete"] = true;
  manifest["sequences"] = nlohmann::json::array();
  double motion_s = 0;
  long bytes = 0;
  int failed = 0;
  for (const auto& r : results) {
    for (const auto& e : r.entries) manifest["sequences"].push_back(e);
    motion_s += r.seconds_of_motion;
    bytes += r.bytes;
    if (!r.error.empty()) {
      manifest["failures"].push_back(r.error);
      ++failed;
      std::fprintf(stderr, "psp synth: %s\n", r.error.c_str());
    }
  }
  write_text_file(mpath, manifest.dump(1) + "\n");
  std::printf(
      "synthesised %zu sequences from %zu clips (%d failed): %.1f min of motion in %.1f s on %d "
      "threads "
      "= %.0fx real time per core; %.1f MB, %.0f MB per hour of motion\nmanifest: %s\n",
      manifest["sequences"].size(), mine.size(), failed, motion_s / 60, wall, a.threads,
      motion_s / wall / std::max(1, a.threads), bytes / 1e6,
      motion_s > 0 ? bytes / 1e6 / (motion_s / 3600) : 0.0, mpath.c_str());
}

}  // namespace

void add_synth(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "synthesise training data: motions on sampled bodies, IMU signals and labels");
  cmd->add_option("--motions", a->motions,
                  "motion files, folders (BVH, AMC) or shared-data .tar.xz archives")
      ->required();
  cmd->add_option("--out", a->out, "output folder")->required();
  cmd->add_option("--bodies", a->bodies, "bodies per clip")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--mode", a->mode,
                  "paper (template x 0.5-1.2) or realistic (MPFB2 ages 3-60, P5-P95)")
      ->capture_default_str();
  cmd->add_option("--height-range", a->height_range, "paper mode: MIN MAX stature in cm")
      ->expected(2);
  cmd->add_option("--age-range", a->age_range, "realistic mode: MIN MAX age in years")->expected(2);
  cmd->add_option("--noise", a->noise, "clean or realistic target-body signals")
      ->capture_default_str();
  cmd->add_option("--split", a->split, "only clips of this split: train, val or test");
  cmd->add_option("--clips", a->clips,
                  "only motion files whose name matches one of these globs (e.g. '005_1[67].bvh')");
  cmd->add_option("--exclude", a->exclude,
                  "leave out motion files whose name matches one of these globs (held-out trials)");
  cmd->add_option("--shard", a->shard, "i/n: this machine's share of the clips");
  cmd->add_option("--seed", a->seed, "master seed")->capture_default_str();
  cmd->add_option("--threads", a->threads, "worker threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--source-fps", a->source_fps, "override the files' frame rate");
  cmd->add_flag("--tpose-first", a->tpose_first,
                "frame 0 of every file is a T-pose (automatic for CMU iClone)");
  cmd->add_option("--data", a->data, "data folder (realistic mode: CDC tables)");
  cmd->add_flag("--mirror", a->mirror,
                "also synthesise every sequence mirrored left-right (x2 data)");
  cmd->add_option("--speed-range", a->speed_range,
                  "MIN MAX playback speed drawn per sequence (e.g. 0.8 1.25)")
      ->expected(2);
  cmd->add_flag("--random-heading", a->random_heading, "turn every sequence to a random heading");
  cmd->add_flag("--froude", a->froude,
                "play every sequence at the body's natural tempo: x sqrt(template / body hip "
                "height), a child's faster cadence (on top of --speed-range)");
  cmd->add_option("--series", a->series,
                  "SECONDS: instead, --bodies series, each one body doing clips of --split one "
                  "after the other for this long (long windows of one wearer: psp train --net "
                  "shape, docs/shape.md)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([a] { run_synth(*a); });
}

}  // namespace psp::apps
