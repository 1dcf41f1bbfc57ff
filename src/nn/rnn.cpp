#include "nn/rnn.h"

#include <fmt/format.h>
#include <torch/torch.h>

#include <chrono>
#include <random>

#include "core/error.h"

namespace psp::nn {

bool RnnConfig::validate(std::string* error) const {
  if (in <= 0 || out <= 0 || hidden <= 0 || layers <= 0 || !(dropout >= 0 && dropout < 1)) {
    if (error) *error = "in, out, hidden and layers must be positive and dropout in [0, 1)";
    return false;
  }
  return true;
}

bool TrainParams::validate(std::string* error) const {
  if (epochs <= 0 || batch <= 0 || window <= 1 || !(lr > 0) || input_noise < 0 || threads <= 0) {
    if (error) *error = "epochs, batch, threads must be positive, window > 1, lr > 0, noise >= 0";
    return false;
  }
  return true;
}

std::string TrainSummary::brief() const {
  return fmt::format("{} steps in {:.1f} s, loss {:.3g} -> {:.3g}", steps, seconds, first_loss, last_loss);
}

void set_threads(int n) { torch::set_num_threads(n); }

namespace {

// the digest 1.1 block; no module named like a Python keyword (deps_eval 1: torch::load pitfall)
struct NetImpl : torch::nn::Module {
  explicit NetImpl(const RnnConfig& c) : cfg(c) {
    if (c.input_linear) lin_in = register_module("lin_in", torch::nn::Linear(c.in, c.hidden));
    lstm = register_module("lstm", torch::nn::LSTM(torch::nn::LSTMOptions(c.input_linear ? c.hidden : c.in, c.hidden)
                                                       .num_layers(c.layers)
                                                       .dropout(c.layers > 1 ? c.dropout : 0.0)
                                                       .batch_first(true)));
    lin_out = register_module("lin_out", torch::nn::Linear(c.hidden, c.out));
  }
  // x: [B, T, in]; returns y [B, T, out] and the final (h, c)
  std::tuple<torch::Tensor, std::tuple<torch::Tensor, torch::Tensor>> forward(
      torch::Tensor x, torch::optional<std::tuple<torch::Tensor, torch::Tensor>> hx = {}) {
    if (cfg.input_linear) x = torch::dropout(torch::relu(lin_in->forward(x)), cfg.dropout, is_training());
    auto [seq, state] = lstm->forward(x, hx);
    return {lin_out->forward(seq), state};
  }
  RnnConfig cfg;
  torch::nn::Linear lin_in{nullptr}, lin_out{nullptr};
  torch::nn::LSTM lstm{nullptr};
};
TORCH_MODULE(Net);

}  // namespace

struct Rnn::Impl {
  explicit Impl(const RnnConfig& c) : net(c) {}
  Net net;
};

Rnn::Rnn(const RnnConfig& config, std::uint64_t seed) {
  std::string err;
  if (!config.validate(&err)) throw Error("network config: " + err);
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(config);
  impl_->net->eval();
}

Rnn::~Rnn() = default;

const RnnConfig& Rnn::config() const { return impl_->net->cfg; }

std::vector<float> Rnn::run(const std::vector<float>& x, int frames) const {
  const RnnConfig& c = config();
  if (frames < 0 || x.size() != size_t(frames) * size_t(c.in)) throw Error("network input: size does not match frames x in");
  c10::InferenceMode guard;
  impl_->net->eval();
  const torch::Tensor in = torch::from_blob(const_cast<float*>(x.data()), {1, frames, c.in}, torch::kFloat32);
  const torch::Tensor y = std::get<0>(impl_->net->forward(in)).contiguous();
  return std::vector<float>(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
}

void Rnn::step(RnnStream& s, const float* x, float* y) const {
  const RnnConfig& c = config();
  c10::InferenceMode guard;
  impl_->net->eval();
  const size_t n = size_t(c.layers) * size_t(c.hidden);
  torch::optional<std::tuple<torch::Tensor, torch::Tensor>> hx;
  if (s.started)
    hx = std::make_tuple(torch::from_blob(s.h.data(), {c.layers, 1, c.hidden}, torch::kFloat32),
                         torch::from_blob(s.c.data(), {c.layers, 1, c.hidden}, torch::kFloat32));
  const torch::Tensor in = torch::from_blob(const_cast<float*>(x), {1, 1, c.in}, torch::kFloat32);
  auto [out, state] = impl_->net->forward(in, hx);
  const torch::Tensor o = out.contiguous(), h = std::get<0>(state).contiguous(), cc = std::get<1>(state).contiguous();
  std::copy_n(o.data_ptr<float>(), c.out, y);
  s.h.resize(n);
  s.c.resize(n);
  std::copy_n(h.data_ptr<float>(), n, s.h.data());
  std::copy_n(cc.data_ptr<float>(), n, s.c.data());
  s.started = true;
}

TrainSummary Rnn::train(const std::vector<Sequence>& data, const TrainParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("training: " + err);
  const RnnConfig& c = config();
  for (const Sequence& s : data)
    if (s.frames < 2 || s.x.size() != size_t(s.frames) * size_t(c.in) || s.y.size() != size_t(s.frames) * size_t(c.out))
      throw Error("training data: a sequence's sizes do not match its frames and the network");
  if (data.empty()) throw Error("training data: no sequences");
  torch::set_num_threads(p.threads);
  torch::manual_seed(p.seed);
  std::mt19937_64 rng(p.seed);
  torch::optim::Adam opt(impl_->net->parameters(), torch::optim::AdamOptions(p.lr));
  impl_->net->train();
  TrainSummary sum;
  const auto t0 = std::chrono::steady_clock::now();
  const int steps_per_epoch = std::max(1, int(data.size()) / p.batch);
  for (int e = 0; e < p.epochs; ++e)
    for (int k = 0; k < steps_per_epoch; ++k) {
      // a batch of equal-length random windows
      std::vector<const Sequence*> pick;
      int w = p.window;
      for (int b = 0; b < p.batch; ++b) {
        pick.push_back(&data[std::uniform_int_distribution<size_t>(0, data.size() - 1)(rng)]);
        w = std::min(w, pick.back()->frames);
      }
      torch::Tensor X = torch::empty({p.batch, w, c.in}), Y = torch::empty({p.batch, w, c.out});
      for (int b = 0; b < p.batch; ++b) {
        const int start = std::uniform_int_distribution<int>(0, pick[size_t(b)]->frames - w)(rng);
        std::copy_n(pick[size_t(b)]->x.data() + size_t(start) * c.in, size_t(w) * c.in, X[b].data_ptr<float>());
        std::copy_n(pick[size_t(b)]->y.data() + size_t(start) * c.out, size_t(w) * c.out, Y[b].data_ptr<float>());
      }
      if (p.input_noise > 0) X = X + p.input_noise * torch::randn_like(X);
      opt.zero_grad();
      const torch::Tensor loss = torch::mse_loss(std::get<0>(impl_->net->forward(X)), Y);
      loss.backward();
      opt.step();
      const double l = loss.item<double>();
      if (sum.steps == 0) sum.first_loss = l;
      sum.last_loss = l;
      ++sum.steps;
    }
  impl_->net->eval();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

namespace {
// the sizes travel with the weights: torch's Module::load would silently take tensors of any shape
torch::Tensor config_tensor(const RnnConfig& c) {
  return torch::tensor({int64_t(c.in), int64_t(c.out), int64_t(c.hidden), int64_t(c.layers), int64_t(c.input_linear)});
}
}  // namespace

void Rnn::save(const std::string& path) const {
  try {
    torch::serialize::OutputArchive ar;
    ar.write("psp_rnn_config", config_tensor(config()));
    impl_->net->save(ar);
    ar.save_to(path);
  } catch (const c10::Error& e) {
    throw Error(path + ": cannot save the network: " + e.what_without_backtrace());
  }
}

void Rnn::load(const std::string& path) {
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    torch::Tensor saved;
    ar.read("psp_rnn_config", saved);
    if (!torch::equal(saved, config_tensor(config())))
      throw Error(path + ": the network in the file has other sizes (in, out, hidden, layers, input_linear) than this one");
    impl_->net->load(ar);
  } catch (const c10::Error& e) {
    throw Error(path + ": cannot load the network (wrong file or sizes?): " + e.what_without_backtrace());
  }
  impl_->net->eval();
}

}  // namespace psp::nn
