// psp train --net ra: trains the acceleration retargeter R_a on `psp synth` output and reports
// its validation error against feeding the target body's accelerations unchanged.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/text_reader.h"
#include "nn/features.h"
#include "nn/rnn.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct TrainArgs {
  std::string net = "ra", data, out, val;
  nn::RnnConfig cfg;
  nn::TrainParams train;
};

std::vector<nn::Sequence> load_all(const std::string& dir) {
  std::vector<nn::Sequence> v;
  const auto files = nn::npz_files(dir);
  Progress bar("load " + fs::path(dir).filename().string(), long(files.size()));
  for (const auto& f : files) {
    v.push_back(nn::ra_sequence_from_npz(f));
    bar.tick();
  }
  return v;
}

nlohmann::json evaluate(const nn::Rnn& net, const std::vector<nn::Sequence>& val) {
  std::vector<double> base(6, 0), ra(6, 0);
  long frames = 0;
  for (const auto& s : val) {
    const auto eb = nn::ra_rmse_per_imu(s, nn::ra_identity_prediction(s));
    const auto er = nn::ra_rmse_per_imu(s, net.run(s.x, s.frames));
    for (int k = 0; k < 6; ++k) {
      base[size_t(k)] += eb[size_t(k)] * eb[size_t(k)] * s.frames;
      ra[size_t(k)] += er[size_t(k)] * er[size_t(k)] * s.frames;
    }
    frames += s.frames;
  }
  nlohmann::json j;
  const char* names[] = {"left_forearm", "right_forearm", "left_lower_leg", "right_lower_leg", "head", "pelvis"};
  double sb = 0, sr = 0;
  for (int k = 0; k < 6; ++k) {
    const double b = std::sqrt(base[size_t(k)] / std::max(1L, frames)), r = std::sqrt(ra[size_t(k)] / std::max(1L, frames));
    j["per_imu"][names[k]] = {{"unchanged_rmse", b}, {"ra_rmse", r}, {"reduction", b > 0 ? 1 - r / b : 0.0}};
    sb += base[size_t(k)];
    sr += ra[size_t(k)];
  }
  j["unchanged_rmse"] = std::sqrt(sb / std::max(1L, 6 * frames));
  j["ra_rmse"] = std::sqrt(sr / std::max(1L, 6 * frames));
  j["reduction"] = sb > 0 ? 1 - std::sqrt(sr / sb) : 0.0;
  j["sequences"] = val.size();
  return j;
}

void run_train(TrainArgs& a) {
  if (a.net != "ra") throw Error("--net: only ra is implemented so far (rv, pnp, pip come with issue 5)");
  a.cfg.in = 18 + 23;
  a.cfg.out = 18;
  const std::vector<nn::Sequence> train = load_all(fs::path(a.data) / "train");
  if (train.empty()) throw Error(a.data + "/train: no npz files (run psp synth first)");
  const std::vector<nn::Sequence> val = load_all(a.val.empty() ? (fs::path(a.data) / "val").string() : a.val);
  nn::Rnn net(a.cfg, a.train.seed);
  fs::create_directories(a.out);
  a.train.checkpoint = (fs::path(a.out) / "ra.ckpt").string();  // every epoch; --resume continues
  const nn::TrainSummary s = net.train(train, a.train);
  std::fprintf(stderr, "psp train: %s\n", s.brief().c_str());
  const std::string model = (fs::path(a.out) / "ra.pt").string();
  net.save(model);
  nlohmann::json j;
  j["net"] = "ra";
  j["config"] = {{"in", a.cfg.in}, {"out", a.cfg.out}, {"hidden", a.cfg.hidden}, {"layers", a.cfg.layers},
                 {"dropout", a.cfg.dropout}};
  j["training"] = {{"sequences", train.size()}, {"epochs", a.train.epochs}, {"steps", s.steps}, {"seconds", s.seconds},
                   {"first_loss", s.first_loss}, {"last_loss", s.last_loss}, {"lr", a.train.lr}, {"seed", a.train.seed}};
  if (!val.empty()) j["validation"] = evaluate(net, val);
  io::write_text_file((fs::path(a.out) / "ra.json").string(), j.dump(2) + "\n");
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

void add_train(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand("train", "train a network on psp synth output (so far: --net ra)");
  cmd->add_option("--net", a->net, "ra (acceleration retargeter)")->capture_default_str();
  cmd->add_option("--data", a->data, "psp synth output folder (train/ and val/)")->required();
  cmd->add_option("--val", a->val, "validation folder (default DATA/val)");
  cmd->add_option("--out", a->out, "output folder")->required();
  cmd->add_option("--hidden", a->cfg.hidden, "LSTM width")->capture_default_str();
  cmd->add_option("--layers", a->cfg.layers, "LSTM layers")->capture_default_str();
  cmd->add_option("--epochs", a->train.epochs, "epochs")->capture_default_str();
  cmd->add_option("--batch", a->train.batch, "sequences per step")->capture_default_str();
  cmd->add_option("--window", a->train.window, "frames per window")->capture_default_str();
  cmd->add_option("--lr", a->train.lr, "Adam learning rate")->capture_default_str();
  cmd->add_option("--noise", a->train.input_noise, "input noise std (scaled units)")->capture_default_str();
  cmd->add_option("--seed", a->train.seed, "seed")->capture_default_str();
  cmd->add_option("--threads", a->train.threads, "torch threads")->capture_default_str();
  cmd->add_flag("--resume", a->train.resume, "continue from OUT/ra.ckpt (written after every epoch)");
  cmd->callback([a] { run_train(*a); });
}

}  // namespace psp::apps
