// psp train --net ra|rv|pip|pnp: trains the retargeters or an estimator's sub-networks (one after
// the other, each separately as PIP does; digest 1.4) on `psp synth` output, validates after every
// epoch, and exports the weights for real-time inference (DIR/<subnet>.npz, nn/fast_net.h).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "apps/psp/commands.h"
#include "core/biquad.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "eval/estimator_eval.h"
#include "eval/retarget_eval.h"
#include "nn/distributed.h"
#include "nn/fast_net.h"
#include "nn/pose_features.h"
#include "nn/rnn.h"
#include "nn/sequence_stream.h"
#include "pipeline/shape_estimate.h"
#include "pipeline/tracker.h"
#include "synth/synth_clip.h"
#include "train/sequences.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct TrainArgs {
  std::string net = "ra", out, val;
  std::vector<std::string> data;
  int hidden = 128, layers = 2, contact_hidden = 64, val_clips = 40, val_frames = 600,
      max_clips = 0;
  nn::TrainParams train;
  nn::StreamParams stream;
  std::vector<double> kin_band;     // --kin-band LOW HIGH
  std::vector<double> energy_band;  // --kin-energy-band LOW HIGH
  double vel_energy = 0;            // --vel-energy W (pnp_vel's energy term)
  int vel_block = 60;               // --vel-energy-block N
  std::string init;                 // --init DIR: start from DIR/<subnet>.npz (fine-tune)
  std::vector<std::string> only;    // --only: train these sub-networks, take the others from --init
  train::SequenceOptions seq;       // from kin_band; --kin-ratios
  std::string upstream;  // --upstream DIR: the estimator whose estimates vel / contact read
};

// the sequences of FOLDER/train (or FOLDER itself) for each folder, as their manifests list them
std::vector<synth::SynthEntry> entries_of(const std::vector<std::string>& dirs, const char* split) {
  std::vector<synth::SynthEntry> all;
  for (const std::string& d : dirs) {
    auto f =
        synth::synth_entries(d, split);  // the manifest's list: never stray files of another run
    if (f.empty())
      throw Error(d + ": no npz files (in it or in " + split + "/; run psp synth first)");
    all.insert(all.end(), f.begin(), f.end());
  }
  return all;
}
std::vector<std::string> files_of(const std::vector<std::string>& dirs, const char* split) {
  std::vector<std::string> f;
  for (synth::SynthEntry& e : entries_of(dirs, split)) f.push_back(std::move(e.path));
  return f;
}

std::vector<nn::Sequence> sequences(nn::SubNet net, const std::vector<synth::SynthClip>& clips,
                                    const train::SequenceOptions& o) {
  std::vector<nn::Sequence> s;
  s.reserve(clips.size());
  for (const auto& c : clips)
    if (c.frames >= 2) s.push_back(train::make_sequence(net, c, o));
  return s;
}

// one network's training data streamed from the files (nn/sequence_stream.h): resident when this
// rank's shard fits in --memory-mb (exact sizes from the manifest's frame counts)
std::unique_ptr<nn::SequenceStream> training_stream(nn::SubNet net,
                                                    const std::vector<synth::SynthEntry>& files,
                                                    const nn::StreamParams& params,
                                                    const train::SequenceOptions& o) {
  const nn::RnnConfig& c = nn::subnet_spec(net).config;
  std::vector<nn::StreamFile> f;
  for (const synth::SynthEntry& e : files)
    f.push_back({e.path, e.frames < 0 ? -1.0 : double(e.frames) * (c.in + c.out) * 4 / 1e6});
  return std::make_unique<nn::SequenceStream>(
      std::move(f),
      [net, o](const std::string& path) {
        const synth::SynthClip clip = synth::load_synth_clip(path);
        return clip.frames >= 2 ? train::make_sequence(net, clip, o) : nn::Sequence{};
      },
      params);
}

nlohmann::json stream_json(const nn::StreamStats& s) {
  return {{"resident", s.resident}, {"shard_files", s.shard_files}, {"reads", s.reads},
          {"skipped", s.skipped},   {"peak_mb", s.peak_mb},         {"wait_s", s.wait_s}};
}

// A band as a causal FIR at 60 Hz: 6 s of impulse response, by when a 0.3 Hz high-pass has
// decayed below 1e-4
std::vector<float> band_fir(double low_hz, double high_hz) {
  return band_pass_impulse(band_pass(low_hz, high_hz, 60.0), 360);
}

// validation of one network on its own inputs: its loss, and an error in physical units;
// `energy_filter`: for a kinematic network, the FIR its energy ratios are read through
nlohmann::json own_validation(const nn::Rnn& net, const nn::SubNetSpec& spec,
                              const std::vector<nn::Sequence>& val,
                              const std::vector<float>& energy_filter = {}) {
  const int out = spec.config.out;
  double sq = 0, base_sq = 0, bce = 0, correct = 0, energy = 0;
  long n = 0, energy_n = 0;
  for (const nn::Sequence& s : val) {
    const std::vector<float> p =
        net.run(s.x, s.frames, spec.config.init == nn::InitKind::output ? s.y.data() : nullptr);
    if (spec.net == nn::SubNet::kin && s.frames >= 120) {  // what the stature estimate reads
      energy += nn::energy_ratio_error(p, s.y, s.frames, out, 60, energy_filter);
      ++energy_n;
    }
    if (spec.net == nn::SubNet::pnp_vel && s.frames >= 120) {  // 1 s displacements' energies
      energy += nn::energy_ratio_error(p, s.y, s.frames, out, 60, {}, 60);
      ++energy_n;
    }
    for (int t = 0; t < s.frames; ++t)
      for (int k = 0; k < out; ++k) {
        const double y = s.y[size_t(t) * size_t(out) + size_t(k)],
                     q = p[size_t(t) * size_t(out) + size_t(k)];
        if (spec.loss == nn::Loss::bce) {
          const double pr = 1 / (1 + std::exp(-q));
          bce -= y * std::log(std::max(pr, 1e-7)) + (1 - y) * std::log(std::max(1 - pr, 1e-7));
          correct += (pr > 0.5) == (y > 0.5);
        } else {
          sq += (q - y) * (q - y);
          if (spec.net == nn::SubNet::ra || spec.net == nn::SubNet::rv) {
            const double b =
                s.x[size_t(t) * size_t(spec.config.in) + size_t(k)];  // unchanged input
            base_sq += (b - y) * (b - y);
          }
        }
        ++n;
      }
  }
  nlohmann::json j;
  if (!n) return j;
  if (spec.loss == nn::Loss::bce) {
    j["bce"] = bce / double(n);
    j["accuracy"] = correct / double(n);
    return j;
  }
  j["mse"] = sq / double(n);
  if (energy_n) j["energy_ratio_error"] = energy / double(energy_n);  // whole sequences
  // physical units: R_a m/s^2 (x 30), R_v m/s (x 2)
  const double unit = spec.net == nn::SubNet::ra   ? 30.0
                      : spec.net == nn::SubNet::rv ? nn::kRvVelScale
                                                   : 1.0;
  j["rmse"] = std::sqrt(sq / double(n)) * unit;
  if (base_sq > 0) {
    j["unchanged_rmse"] = std::sqrt(base_sq / double(n)) * unit;
    j["reduction"] = 1 - std::sqrt(sq / base_sq);
  }
  return j;
}

nlohmann::json score_json(const eval::EstimatorScore& s) {
  return {{"sip_deg", s.pose.sip_deg},
          {"angle_deg", s.pose.angle_deg},
          {"joint_cm", s.pose.joint_cm},
          {"jitter_kms3", s.pose.jitter_kms3},
          {"gt_jitter_kms3", s.pose.gt_jitter_kms3},
          {"contact_accuracy", s.contact_accuracy},
          {"velocity_rmse", s.velocity_rmse},
          {"frames", s.pose.frames},
          {"nonfinite", s.nonfinite},
          {"us_per_frame", s.us_per_frame}};
}

bool is_estimator(const std::string& net) { return net == "pip" || net == "pnp"; }

bool is_only(const TrainArgs& a, const std::string& name) {
  return std::find(a.only.begin(), a.only.end(), name) != a.only.end();
}

// --only names sub-networks of --net (pnp_vel or vel) and needs --init for the rest
void check_only(TrainArgs& a, const std::vector<nn::SubNet>& nets) {
  if (a.only.empty()) return;
  if (a.init.empty()) throw Error("psp train: --only needs --init (where the others come from)");
  for (std::string& o : a.only) {
    bool found = false;
    for (nn::SubNet n : nets) {
      const std::string name = nn::subnet_spec(n).name;
      if (name == o || name == a.net + "_" + o) o = name, found = true;
    }
    if (!found) throw Error("psp train: --only: " + o + ": not a sub-network of " + a.net);
  }
}

// a sub-network --only leaves out: --init's weights and record, unless --out has them already
void copy_from_init(const TrainArgs& a, const std::string& name, const std::string& base) {
  for (const char* ext : {".npz", ".json"}) {
    const fs::path from = fs::path(a.init) / (name + ext), to = base + ext;
    if (fs::exists(to)) continue;
    if (!fs::exists(from)) throw Error("psp train: --init: " + from.string() + ": not found");
    fs::copy_file(from, to);
  }
  std::fprintf(stderr, "psp train: %s taken from %s (not in --only)\n", name.c_str(),
               a.init.c_str());
}

// --kin-energy, --kin-energy-band, --vel-energy: the energy term (nn/rnn.h) of the kinematic or
// velocity network; sets the kinematic one's FIR
void check_energy_options(TrainArgs& a, bool banded) {
  if (a.train.energy_weight > 0 && a.net != "kin")
    throw Error("psp train: --kin-energy is for --net kin only");
  if (a.train.energy_weight > 0 && !a.train.padded)
    throw Error("psp train: --kin-energy needs --padded-windows (whole windows, masked)");
  if (a.vel_energy > 0 && a.net != "pnp")
    throw Error("psp train: --vel-energy is for --net pnp (its velocity network)");
  if (a.vel_energy > 0 && !a.train.padded)
    throw Error("psp train: --vel-energy needs --padded-windows (whole windows, masked)");
  if (a.energy_band.empty()) return;
  const double lo = a.energy_band[0], hi = a.energy_band[1];
  if (a.train.energy_weight <= 0 || banded)
    throw Error("psp train: --kin-energy-band is for --kin-energy on a full-band network");
  if (!(lo > 0 && hi > lo && hi < 15))
    throw Error(fmt::format("psp train: --kin-energy-band: {} {}: 0 < LOW < HIGH < 15 Hz", lo, hi));
  a.train.energy_filter = band_fir(lo, hi);
}

void run_train(TrainArgs& a) {
  const std::vector<nn::SubNet> nets = nn::subnets_of(a.net);  // validates --net
  std::string err;
  if (!a.train.validate(&err)) throw Error("psp train: " + err);
  if (a.kin_band.size() == 2) a.seq.kin_band_hz = {a.kin_band[0], a.kin_band[1]};
  const auto& band = a.seq.kin_band_hz;
  const bool banded = band[0] > 0 || band[1] > 0;
  if (banded && a.net != "kin") throw Error("psp train: --kin-band is for --net kin only");
  check_energy_options(a, banded);
  // what the estimate reads of a kinematic network: its output band-passed (the calibration's
  // default band) unless already banded, or through the energy term's own band
  const pipeline::ShapeCalibration shape_defaults;
  const std::vector<float> report_filter =
      a.net != "kin" || banded ? std::vector<float>{}
      : a.train.energy_filter.empty()
          ? band_fir(shape_defaults.band_low_hz, shape_defaults.band_high_hz)
          : a.train.energy_filter;
  if (banded && !(band[0] > 0 && band[1] > band[0] && band[1] < 15))
    throw Error(fmt::format("psp train: --kin-band: {} {}: 0 < LOW < HIGH < 15 Hz expected",
                            band[0], band[1]));
  if (a.seq.kin_ratios && a.net != "kin")
    throw Error("psp train: --kin-ratios is for --net kin only");
  if (!a.upstream.empty() && a.net != "pnp" && a.net != "rv")
    throw Error(
        "psp train: --upstream is for --net pnp (its velocity and contact networks) and --net rv");
  if (!(a.seq.upstream_gain >= 0 && a.seq.upstream_gain <= 10))
    throw Error(fmt::format("psp train: --upstream-gain: {}: 0..10 expected", a.seq.upstream_gain));
  nn::EstimatorModel upstream;  // outlives the streams that read it
  if (!a.upstream.empty() && a.net == "rv") {
    a.seq.upstream_rv = pipeline::load_networks(a.upstream, pipeline::Method::pnp_r);
  } else if (!a.upstream.empty()) {  // pnp
    upstream = nn::load_estimator(a.upstream, nn::EstimatorKind::pnp);
    a.seq.upstream = &upstream;
  }
  fs::create_directories(a.out);
  if (!a.stream.validate(&err))
    throw Error("psp train: --memory-mb / --read-threads / --read-ahead: " + err);
  std::vector<synth::SynthEntry> train_files = entries_of(a.data, "train");
  if (a.max_clips > 0 && int(train_files.size()) > a.max_clips)
    train_files.resize(size_t(a.max_clips));
  std::vector<synth::SynthClip> val = synth::load_synth_clips(
      files_of({a.val.empty() ? (fs::path(a.data[0]) / "val").string() : a.val}, "val"), "val");
  // a fixed, spread subset for per-epoch validation
  std::vector<synth::SynthClip> quick;
  for (size_t k = 0; k < val.size() && int(quick.size()) < a.val_clips;
       k += std::max<size_t>(1, val.size() / size_t(a.val_clips)))
    quick.push_back(val[k]);
  nn::set_threads(a.train.threads);
  // a rank of a data-parallel job when WORLD_SIZE > 1 (nn/distributed.h, docs/distributed.md):
  // every rank trains; rank 0 alone writes checkpoints, networks and records
  const nn::DistributedParams job = nn::distributed_from_env();
  std::unique_ptr<nn::ProcessGroup> group;
  if (job.world > 1) {
    group = std::make_unique<nn::ProcessGroup>(job);
    std::fprintf(stderr, "psp train: rank %d of %d (%s:%d), %d sequences per rank and step\n",
                 job.rank, job.world, job.master_addr.c_str(), job.master_port, a.train.batch);
  }
  const bool writer = job.rank == 0;
  nlohmann::json summary;
  summary["net"] = a.net;
  summary["train_clips"] = train_files.size();
  summary["val_clips"] = val.size();
  long train_frames = 0;
  for (const auto& e : train_files) train_frames += e.frames;
  for (const auto& e : train_files)
    if (e.frames < 0) train_frames = -1;  // a folder without manifest: unknown before reading
  if (train_frames >= 0) summary["train_minutes"] = double(train_frames) / 60.0 / 60.0;
  nn::StreamParams stream = a.stream;
  stream.rank = job.rank;  // every rank streams its own shard of the files
  stream.world = job.world;
  stream.admit_per_step = a.train.batch;
  stream.seed = a.train.seed;
  check_only(a, nets);
  for (nn::SubNet n : nets) {
    const nn::SubNetSpec spec = nn::subnet_spec(n);
    const std::string base = (fs::path(a.out) / spec.name).string();
    if (!a.only.empty() && !is_only(a, spec.name)) {  // kept as --init has it
      if (writer) copy_from_init(a, spec.name, base);
      summary["subnets"][spec.name] = {{"copied_from", (fs::path(a.init) / spec.name).string()}};
      continue;
    }
    if (a.train.resume && fs::exists(base + ".json") && fs::exists(base + ".npz")) {
      std::fprintf(stderr, "psp train: %s already trained (%s.json), skipped\n", spec.name,
                   base.c_str());
      summary["subnets"][spec.name] =
          nlohmann::json::parse(TextFile::load(base + ".json").content());
      continue;
    }
    nn::RnnConfig cfg = spec.config;
    if (n == nn::SubNet::kin && a.seq.kin_ratios) cfg.in = nn::kKinInputsRatios;
    cfg.hidden = spec.loss == nn::Loss::bce ? a.contact_hidden : a.hidden;
    cfg.layers = cfg.kind == nn::NetKind::mlp ? spec.config.layers : a.layers;
    std::fprintf(stderr, "psp train: %s (%d -> %d, %s %d x %d)\n", spec.name, cfg.in, cfg.out,
                 cfg.kind == nn::NetKind::mlp ? "MLP" : "LSTM", cfg.layers, cfg.hidden);
    const std::unique_ptr<nn::SequenceStream> tr = training_stream(n, train_files, stream, a.seq);
    train::SequenceOptions val_seq = a.seq;  // validation without simulated gaps or holds
    val_seq.gap_fraction = 0;
    val_seq.hold_rate = 0;
    const std::vector<nn::Sequence> vq = sequences(n, quick, val_seq);
    nn::Rnn net(cfg, a.train.seed);
    const std::string init = a.init.empty() ? "" : (fs::path(a.init) / spec.name).string() + ".npz";
    if (!init.empty()) {  // a checkpoint in --out (--resume) still wins: Rnn::train loads it after
      if (!fs::exists(init)) throw Error("psp train: --init: " + init + ": not found");
      net.import_npz(init);
      std::fprintf(stderr, "psp train: %s starts from %s\n", spec.name, init.c_str());
    }
    nn::TrainParams p = a.train;
    p.group = group.get();
    p.progress = p.progress && writer;
    p.loss = spec.loss;
    p.noise_per_input = spec.noise;
    p.checkpoint = base + ".ckpt";
    if (n == nn::SubNet::pnp_vel && a.vel_energy > 0)  // on its displacements (docs/nn.md)
      p.energy_weight = a.vel_energy, p.energy_block = a.vel_block;
    nlohmann::json history = nlohmann::json::array();
    const bool chain =
        is_estimator(a.net) && (n == nn::SubNet::pip_rot || n == nn::SubNet::pnp_rot);
    p.on_epoch = [&](int epoch) {
      nlohmann::json h = own_validation(net, spec, vq, report_filter);
      h["epoch"] = epoch;
      if (chain) {  // the pose is complete once the rotation net exists: the paper's metrics
        net.export_npz(base + ".npz");
        const auto model = nn::load_estimator(a.out, nn::estimator_kind(a.net), true);
        h["pose"] = score_json(eval::score_estimator(model, quick, a.val_frames));
      }
      history.push_back(h);
      return h.dump();
    };
    const nn::TrainSummary s = net.train(*tr, p);
    const nn::StreamStats ts = tr->stats();
    if (writer)
      std::fprintf(stderr,
                   "psp train: %s: %s; data %s: %ld files, %ld reads, at most %.0f MB resident, "
                   "%.1f s waiting for the readers\n",
                   spec.name, s.brief().c_str(), ts.resident ? "resident" : "streamed",
                   ts.shard_files, ts.reads, ts.peak_mb, ts.wait_s);
    if (s.epochs_done < p.epochs) {  // --stop-after: the checkpoint holds it; --resume continues
      if (writer)
        std::fprintf(stderr, "psp train: %s stopped at epoch %d of %d; run again with --resume\n",
                     spec.name, s.epochs_done, p.epochs);
      return;
    }
    if (!writer) continue;  // rank 0 writes (the others have the same weights)
    net.save(base + ".pt");
    net.export_npz(base + ".npz");
    nlohmann::json j;
    j["config"] = {{"in", cfg.in},
                   {"out", cfg.out},
                   {"hidden", cfg.hidden},
                   {"layers", cfg.layers},
                   {"kind", cfg.kind == nn::NetKind::mlp ? "mlp" : "lstm"},
                   {"input_linear", cfg.input_linear},
                   {"dropout", cfg.dropout}};
    j["training"] = {{"sequences", ts.shard_files},
                     {"stream", stream_json(ts)},
                     {"epochs", p.epochs},
                     {"steps", s.steps},
                     {"seconds", s.seconds},
                     {"first_loss", s.first_loss},
                     {"last_loss", s.last_loss},
                     {"lr", p.lr},
                     {"lr_final", p.lr_final},
                     {"seed", p.seed},
                     {"batch", p.batch},
                     {"window", p.window},
                     {"padded_windows", p.padded},
                     {"accumulate_to", p.accumulate_to},
                     {"energy_weight", p.energy_weight},
                     {"energy_block", p.energy_block},
                     {"energy_band_hz", a.energy_band},
                     {"threads", p.threads},
                     {"resumed_at_epoch", s.first_epoch}};
    if (!init.empty()) j["training"]["init"] = init;
    if (a.seq.gap_fraction > 0)
      j["training"]["gaps"] = {{"fraction", a.seq.gap_fraction}, {"seconds", a.seq.gap_s}};
    if (a.seq.hold_rate > 0) j["training"]["hold_rate"] = a.seq.hold_rate;
    if ((a.seq.upstream && (n == nn::SubNet::pnp_vel || n == nn::SubNet::pnp_contact)) ||
        (a.seq.upstream_rv && n == nn::SubNet::rv))
      j["training"]["upstream"] = {{"models", a.upstream}, {"gain", a.seq.upstream_gain}};
    if (n == nn::SubNet::kin && banded)  // the shape estimate compares it unfiltered
      j["target_band_hz"] = a.seq.kin_band_hz;
    j["history"] = history;
    const std::vector<nn::Sequence> vall = sequences(n, val, val_seq);
    j["validation"] = own_validation(net, spec, vall, report_filter);
    if (n == nn::SubNet::ra || n == nn::SubNet::rv)  // streamed through the run-time inference
      j["validation"]["streamed"] = eval::retarget_score(nn::load_fast_net(base + ".npz"), n, val);
    write_text_file(base + ".json", j.dump(2) + "\n");
    summary["subnets"][spec.name] = j;
  }
  if (group) group->barrier();  // every rank done before rank 0 reports
  if (!writer) return;
  if (is_estimator(a.net)) {
    const auto model = nn::load_estimator(a.out, nn::estimator_kind(a.net));
    summary["validation"] = score_json(eval::score_estimator(model, val));
  }
  // <net>-train.json: the run (for ra / rv the sub-network record is ra.json / rv.json itself)
  write_text_file((fs::path(a.out) / (a.net + "-train.json")).string(), summary.dump(2) + "\n");
  // a short summary; the whole record (history, validation) is in the file, not on the terminal
  const std::string record = (fs::path(a.out) / (a.net + "-train.json")).string();
  std::fprintf(stderr, "psp train: %s done; the record (per-epoch history, validation) in %s\n",
               a.net.c_str(), record.c_str());
  if (summary.contains("validation"))
    std::printf("%s validation: %s\n", a.net.c_str(), summary["validation"].dump().c_str());
}

}  // namespace

void add_train(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand(
      "train", "train R_a, R_v or an estimator (PIP-style, PNP-style) on psp synth output");
  cmd->add_option("--net", a->net,
                  "ra | rv | pip | pnp | kin (for the stature estimate, docs/shape.md)")
      ->capture_default_str();
  cmd->add_option("--data", a->data,
                  "psp synth output folders (their train/ subfolder, or the npz in them)")
      ->required();
  cmd->add_option("--val", a->val, "validation folder (default DATA/val)");
  cmd->add_option("--out", a->out, "output folder: <subnet>.npz (inference), .pt, .ckpt, .json")
      ->required();
  cmd->add_option("--hidden", a->hidden, "LSTM width (the papers: 256 PIP, 512 PNP / PSP)")
      ->capture_default_str();
  cmd->add_option("--layers", a->layers, "LSTM layers (the papers: 2 PIP, 3 PNP, 4 PSP)")
      ->capture_default_str();
  cmd->add_option("--contact-hidden", a->contact_hidden, "width of the contact networks")
      ->capture_default_str();
  cmd->add_option("--epochs", a->train.epochs, "epochs")->capture_default_str();
  cmd->add_option("--kin-band", a->kin_band,
                  "kin: train on the relative accelerations band-passed to LOW HIGH Hz (the "
                  "band the stature estimate compares; default: the full band)")
      ->expected(2);
  cmd->add_flag("--kin-ratios", a->seq.kin_ratios,
                "kin: six more inputs, the sensors' relative acceleration sizes (size-free; "
                "96 inputs, docs/shape.md)");
  cmd->add_option("--kin-energy", a->train.energy_weight,
                  "kin: add W x the squared errors of the per-window log energy ratios the "
                  "stature estimate reads to the loss (needs --padded-windows; docs/shape.md)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--vel-energy", a->vel_energy,
                  "pnp: add W x the same energy term to the velocity network's loss, on its "
                  "--vel-energy-block frame sums (displacements; needs --padded-windows)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--vel-energy-block", a->vel_block, "frames per displacement of --vel-energy")
      ->check(CLI::Range(1, 600))
      ->capture_default_str();
  cmd->add_option("--kin-energy-band", a->energy_band,
                  "kin, with --kin-energy: band-pass prediction and target to LOW HIGH Hz within "
                  "each window before their energies (for a full-band network, whose output the "
                  "estimate band-passes)")
      ->expected(2);
  cmd->add_option("--batch", a->train.batch, "sequences per step")->capture_default_str();
  cmd->add_option("--window", a->train.window,
                  "frames per window (at most the batch's shortest clip unless "
                  "--padded-windows, docs/nn.md)")
      ->capture_default_str();
  cmd->add_option("--accumulate-to", a->train.accumulate_to,
                  "the accumulated velocity loss sums n = 1, 3, 9, ... frames up to this "
                  "(TransPose: 27; longer needs --padded-windows and a --window that long)")
      ->capture_default_str();
  cmd->add_flag("--padded-windows", a->train.padded,
                "windows of up to --window frames from every clip, shorter ones padded and masked "
                "out of the loss (default: every window of a batch cropped to its shortest clip)");
  cmd->add_option("--lr", a->train.lr, "Adam learning rate")->capture_default_str();
  cmd->add_option("--lr-final", a->train.lr_final,
                  "decay the learning rate exponentially to this by the last epoch (0 = constant)");
  cmd->add_option("--seed", a->train.seed, "seed")->capture_default_str();
  cmd->add_option("--threads", a->train.threads, "torch threads")->capture_default_str();
  cmd->add_option("--val-clips", a->val_clips, "clips for the per-epoch validation")
      ->capture_default_str();
  cmd->add_option("--val-frames", a->val_frames,
                  "frames per clip for the per-epoch pose validation")
      ->capture_default_str();
  cmd->add_option("--max-clips", a->max_clips, "use only the first N training clips (0 = all)")
      ->capture_default_str();
  cmd->add_option("--memory-mb", a->stream.memory_mb,
                  "training sequences held in memory at most; a larger set streams from its "
                  "files (read ahead, the oldest leaving as new ones come)")
      ->capture_default_str();
  cmd->add_option("--read-threads", a->stream.threads, "threads decoding the training files")
      ->capture_default_str();
  cmd->add_option("--read-ahead", a->stream.read_ahead, "sequences decoded ahead of the trainer")
      ->capture_default_str();
  cmd->add_option("--stop-after", a->train.stop_after,
                  "stop after N epochs of this run (continue with --resume)");
  cmd->add_option("--gaps", a->seq.gap_fraction,
                  "simulate a lost sensor (0.3-1.5 s, as psp live feeds it) in this fraction of "
                  "the training clips")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--holds", a->seq.hold_rate,
                  "simulate lost samples: each site's sample of a frame is missing with this "
                  "probability and held as psp live holds it (e.g. 0.05)")
      ->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--upstream", a->upstream,
                  "pnp: the velocity and contact networks read the joint positions of the pose "
                  "this model folder's estimator predicts from each clip, as at run time, instead "
                  "of the truth; rv: R_v reads the joint velocities this folder's R_a and "
                  "estimator predict from each clip's own signals (docs/nn.md)");
  cmd->add_option("--upstream-gain", a->seq.upstream_gain,
                  "with --upstream: read truth + K (estimate - truth), K > 1 amplifying the "
                  "estimator's own error")
      ->capture_default_str();
  cmd->add_option("--init", a->init,
                  "start every sub-network trained from DIR/<subnet>.npz (a shipped model set, "
                  "float16 or float32: fine-tune it; with --resume a checkpoint in --out wins)");
  cmd->add_option("--only", a->only,
                  "train only these sub-networks (e.g. vel contact); the others are copied from "
                  "--init")
      ->delimiter(',');
  cmd->add_flag("--resume", a->train.resume,
                "skip finished sub-networks, continue the current one from its checkpoint");
  cmd->callback([a] { run_train(*a); });
}

}  // namespace psp::apps
