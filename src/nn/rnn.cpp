#include "nn/rnn.h"

#include <ATen/CPUGeneratorImpl.h>
#include <fmt/format.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "io/npz.h"
#include "nn/distributed_impl.h"
#include "nn/fast_net.h"
#include "nn/sequence_source.h"

namespace psp::nn {

void set_threads(int n) { torch::set_num_threads(n); }

namespace {

// the digest 1.1 blocks; no module named like a Python keyword (deps_eval 1: torch::load pitfall)
struct NetImpl : torch::nn::Module {
  explicit NetImpl(const RnnConfig& c) : cfg(c) {
    if (c.kind == NetKind::mlp) {
      int w = c.in;
      for (int k = 0; k < c.layers; ++k, w = c.hidden)
        mlp.push_back(register_module("mlp" + std::to_string(k), torch::nn::Linear(w, c.hidden)));
      lin_out = register_module("lin_out", torch::nn::Linear(w, c.out));
      return;
    }
    if (c.input_linear) lin_in = register_module("lin_in", torch::nn::Linear(c.in, c.hidden));
    lstm = register_module(
        "lstm", torch::nn::LSTM(torch::nn::LSTMOptions(c.input_linear ? c.hidden : c.in, c.hidden)
                                    .num_layers(c.layers)
                                    .dropout(c.layers > 1 ? c.dropout : 0.0)
                                    .batch_first(true)));
    lin_out = register_module("lin_out", torch::nn::Linear(c.hidden, c.out));
    if (c.init != InitKind::none) {
      const int hl = c.hidden * c.layers;
      init_net.push_back(register_module("init0", torch::nn::Linear(c.out, c.hidden)));
      init_net.push_back(register_module("init1", torch::nn::Linear(c.hidden, hl)));
      init_net.push_back(register_module("init2", torch::nn::Linear(hl, 2 * hl)));
    }
  }
  // (h0, c0) [L, B, H] from the first outputs y0 [B, out]: flat order [h|c][layer][unit] (PIP's
  // view)
  std::tuple<torch::Tensor, torch::Tensor> initial_state(torch::Tensor y0) {
    torch::Tensor z = torch::relu(init_net[0]->forward(y0));
    z = torch::relu(init_net[1]->forward(z));
    z = init_net[2]
            ->forward(z)
            .view({-1, 2, cfg.layers, cfg.hidden})
            .permute({1, 2, 0, 3})
            .contiguous();
    return {z[0], z[1]};
  }
  // x: [B, T, in]; returns y [B, T, out] and the final (h, c)
  std::tuple<torch::Tensor, std::tuple<torch::Tensor, torch::Tensor>> forward(
      torch::Tensor x, torch::optional<std::tuple<torch::Tensor, torch::Tensor>> hx = {}) {
    if (cfg.kind == NetKind::mlp) {
      for (auto& l : mlp)
        x = torch::dropout(torch::relu(l->forward(x)), cfg.dropout, is_training());
      return {lin_out->forward(x), {}};
    }
    if (cfg.input_linear)
      x = torch::dropout(torch::relu(lin_in->forward(x)), cfg.dropout, is_training());
    auto [seq, state] = lstm->forward(x, hx);
    return {lin_out->forward(seq), state};
  }
  RnnConfig cfg;
  torch::nn::Linear lin_in{nullptr}, lin_out{nullptr};
  torch::nn::LSTM lstm{nullptr};
  std::vector<torch::nn::Linear> mlp, init_net;
};
TORCH_MODULE(Net);

// the first state of a batch: none, or the init net on y0 (InitKind::output) or on zeros
torch::optional<std::tuple<torch::Tensor, torch::Tensor>> first_state(Net& net,
                                                                      const torch::Tensor& y0) {
  if (net->cfg.kind == NetKind::mlp || net->cfg.init == InitKind::none) return {};
  return net->initial_state(net->cfg.init == InitKind::zero ? torch::zeros_like(y0) : y0);
}

// the accumulated loss's sums: n = 1, 3, 9, ... up to `longest` (TransPose Eq. 8: 27)
std::vector<int64_t> horizons(int longest) {
  std::vector<int64_t> n;
  for (int64_t k = 1; k <= longest; k *= 3) n.push_back(k);
  return n;
}

// [B, T, k] -> [B, T / n, k]: the sums of consecutive n-frame blocks (the remainder left out)
torch::Tensor block_sums(const torch::Tensor& d, int64_t n) {
  const int64_t m = d.size(1) / n;
  return d.narrow(1, 0, m * n).reshape({d.size(0), m, n, d.size(2)}).sum(2);
}

torch::Tensor loss_of(Loss kind, const torch::Tensor& pred, const torch::Tensor& y, int longest) {
  if (kind == Loss::bce) return torch::binary_cross_entropy_with_logits(pred, y);
  if (kind == Loss::mse) return torch::mse_loss(pred, y);
  // accumulated (TransPose Eq. 8): errors of n-frame sums, n = 1, 3, 9, 27 (or to `longest`)
  const torch::Tensor d = pred - y;
  torch::Tensor total = torch::zeros({}, pred.options());
  const int64_t T = d.size(1);
  for (int64_t n : horizons(longest)) {
    if (T < n) break;
    total = total + block_sums(d, n).pow(2).mean();
  }
  return total;
}

// The same over the frames where mask [B, T, 1] is 1 (padded windows); an accumulated n-frame sum
// counts only when all its frames are real. With a mask of ones it equals loss_of.
torch::Tensor masked_loss_of(Loss kind, const torch::Tensor& pred, const torch::Tensor& y,
                             const torch::Tensor& mask, int longest) {
  const double out = double(pred.size(2));
  auto mean_over = [out](const torch::Tensor& e, const torch::Tensor& m) {
    return (e * m).sum() / (m.sum() * out).clamp_min(1.0);
  };
  if (kind == Loss::bce)
    return mean_over(torch::binary_cross_entropy_with_logits(pred, y, {}, {}, at::Reduction::None),
                     mask);
  if (kind == Loss::mse) return mean_over((pred - y).pow(2), mask);
  const torch::Tensor d = pred - y;  // a sum with a padded frame is left out whole, below
  torch::Tensor total = torch::zeros({}, pred.options());
  const int64_t T = d.size(1);
  for (int64_t n : horizons(longest)) {
    if (T < n) break;
    const torch::Tensor whole = (block_sums(mask, n) > n - 0.5).to(mask.dtype());  // all real
    total = total + mean_over(block_sums(d, n).pow(2), whole);
  }
  return total;
}

// [B, T, C] through a causal FIR h [L] along T (zero history): one depthwise convolution
torch::Tensor causal_fir(const torch::Tensor& a, const torch::Tensor& h) {
  const int64_t C = a.size(2), L = h.size(0);
  const torch::Tensor x = torch::constant_pad_nd(a.permute({0, 2, 1}), {L - 1, 0});
  const torch::Tensor w = h.flip(0).reshape({1, 1, L}).expand({C, 1, L}).contiguous();
  namespace F = torch::nn::functional;
  return F::conv1d(x, w, F::Conv1dFuncOptions().groups(C)).permute({0, 2, 1});
}

// TrainParams::energy_weight: what the stature estimate reads (docs/shape.md "How it works" 2),
// per window b and output group g (a leaf sensor's 3 components) over its real frames after the
// warm-up: the energies E_pp, E_yy and the cross energy E_py (means per frame), the errors of its
// two scale estimates e1 = 0.5 ln(E_pp / E_yy) and e2 = ln(E_py / E_yy), E_py bounded below by a
// correlation of 0.1 as there; mean of e1^2 + e2^2 over the windows with a second of signal.
// The floor (5 % of the batch's mean target energy) keeps a still window's ratio from ruling.
// With `block` > 1 the same on block-frame sums (a velocity network's displacements).
constexpr int64_t kEnergyMinFrames = 60;  // a second of signal

torch::Tensor energy_ratio_loss(const torch::Tensor& pred_in, const torch::Tensor& y_in,
                                const torch::Tensor& mask, int warmup, const torch::Tensor& filter,
                                int block) {
  torch::Tensor pred = filter.defined() ? causal_fir(pred_in, filter) : pred_in;
  torch::Tensor y = filter.defined() ? causal_fir(y_in, filter) : y_in;
  torch::Tensor m = mask.clone();  // [B, T, 1]
  if (warmup > 0) m.narrow(1, 0, std::min<int64_t>(warmup, m.size(1))).zero_();
  if (block > 1) {  // n-frame sums; a sum counts only when all its frames do
    pred = block_sums(pred, block), y = block_sums(y, block);
    m = (block_sums(m, block) > block - 0.5).to(m.dtype());
  }
  const int64_t B = pred.size(0), T = pred.size(1), G = pred.size(2) / 3;
  const torch::Tensor count = m.sum(1);  // [B, 1]: frames (or sums) counted
  auto energy = [&](const torch::Tensor& a, const torch::Tensor& b) {
    return (a * b * m).reshape({B, T, G, 3}).sum(3).sum(1) / count.clamp_min(1.0);  // [B, G]
  };
  const torch::Tensor epp = energy(pred, pred), eyy = energy(y, y), epy = energy(pred, y);
  const torch::Tensor floor = 0.05 * eyy.mean().detach() + 1e-12;
  const torch::Tensor e1 = 0.5 * torch::log((epp + floor) / (eyy + floor));
  const torch::Tensor cross = torch::maximum(epy, 0.1 * torch::sqrt(epp * eyy + 1e-20));
  const torch::Tensor e2 = torch::log((cross + floor) / (eyy + floor));
  const torch::Tensor valid =
      (count * double(block) >= double(kEnergyMinFrames)).to(pred.dtype());  // [B, 1]
  return ((e1.pow(2) + e2.pow(2)) * valid).sum() / (valid.sum() * double(G)).clamp_min(1.0);
}

// an FIR as a tensor (undefined when empty)
torch::Tensor filter_tensor(const std::vector<float>& h) {
  if (h.empty()) return {};
  return torch::from_blob(const_cast<float*>(h.data()), {int64_t(h.size())}, torch::kFloat32)
      .clone();
}

}  // namespace

double energy_ratio_error(const std::vector<float>& pred, const std::vector<float>& y, int frames,
                          int out, int warmup, const std::vector<float>& filter, int block) {
  if (frames <= 0 || out <= 0 || out % 3 || block < 1 ||
      pred.size() != size_t(frames) * size_t(out) || y.size() != pred.size())
    throw Error("energy_ratio_error: sizes do not match frames x out (out a multiple of 3)");
  c10::InferenceMode guard;
  auto t = [&](const std::vector<float>& v) {
    return torch::from_blob(const_cast<float*>(v.data()), {1, frames, out}, torch::kFloat32);
  };
  return energy_ratio_loss(t(pred), t(y), torch::ones({1, frames, 1}), warmup,
                           filter_tensor(filter), block)
      .item<double>();
}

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

std::vector<float> Rnn::run(const std::vector<float>& x, int frames, const float* init) const {
  const RnnConfig& c = config();
  if (frames < 0 || x.size() != size_t(frames) * size_t(c.in))
    throw Error("network input: size does not match frames x in");
  if (c.init == InitKind::output && !init)
    throw Error("network input: this network needs its first output (init)");
  c10::InferenceMode guard;
  impl_->net->eval();
  const torch::Tensor in =
      torch::from_blob(const_cast<float*>(x.data()), {1, frames, c.in}, torch::kFloat32);
  const torch::Tensor y0 =
      init ? torch::from_blob(const_cast<float*>(init), {1, c.out}, torch::kFloat32)
           : torch::zeros({1, c.out});
  const torch::Tensor y =
      std::get<0>(impl_->net->forward(in, first_state(impl_->net, y0))).contiguous();
  return std::vector<float>(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
}

void Rnn::reset(RnnStream& s, const float* init) const {
  const RnnConfig& c = config();
  s.started = false;
  if (c.kind == NetKind::mlp || c.init == InitKind::none) return;
  if (c.init == InitKind::output && !init)
    throw Error("network stream: this network needs its first output (init)");
  c10::InferenceMode guard;
  impl_->net->eval();
  const torch::Tensor y0 =
      init ? torch::from_blob(const_cast<float*>(init), {1, c.out}, torch::kFloat32)
           : torch::zeros({1, c.out});
  auto [h, cc] = impl_->net->initial_state(y0);
  const size_t n = size_t(c.layers) * size_t(c.hidden);
  const torch::Tensor hc = h.contiguous(), ccc = cc.contiguous();
  s.h.assign(hc.data_ptr<float>(), hc.data_ptr<float>() + n);
  s.c.assign(ccc.data_ptr<float>(), ccc.data_ptr<float>() + n);
  s.started = true;
}

void Rnn::step(RnnStream& s, const float* x, float* y) const {
  const RnnConfig& c = config();
  c10::InferenceMode guard;
  impl_->net->eval();
  if (c.kind == NetKind::mlp) {
    const torch::Tensor in = torch::from_blob(const_cast<float*>(x), {1, 1, c.in}, torch::kFloat32);
    const torch::Tensor o = std::get<0>(impl_->net->forward(in)).contiguous();
    std::copy_n(o.data_ptr<float>(), c.out, y);
    return;
  }
  if (!s.started && c.init == InitKind::zero) reset(s);
  if (!s.started && c.init == InitKind::output)
    throw Error("network stream: call reset with the first output first");
  const size_t n = size_t(c.layers) * size_t(c.hidden);
  torch::optional<std::tuple<torch::Tensor, torch::Tensor>> hx;
  if (s.started)
    hx = std::make_tuple(torch::from_blob(s.h.data(), {c.layers, 1, c.hidden}, torch::kFloat32),
                         torch::from_blob(s.c.data(), {c.layers, 1, c.hidden}, torch::kFloat32));
  const torch::Tensor in = torch::from_blob(const_cast<float*>(x), {1, 1, c.in}, torch::kFloat32);
  auto [out, state] = impl_->net->forward(in, hx);
  const torch::Tensor o = out.contiguous(), h = std::get<0>(state).contiguous(),
                      cc = std::get<1>(state).contiguous();
  std::copy_n(o.data_ptr<float>(), c.out, y);
  s.h.resize(n);
  s.c.resize(n);
  std::copy_n(h.data_ptr<float>(), n, s.h.data());
  std::copy_n(cc.data_ptr<float>(), n, s.c.data());
  s.started = true;
}

// The training loop: epochs of shuffled mini-batches, validation, checkpoints and resume; ~130
// lines because every piece shares the optimizer, the schedule and the history it records.
namespace {
bool fits(const Sequence& s, const RnnConfig& c) {
  return s.frames >= 2 && s.x.size() == size_t(s.frames) * size_t(c.in) &&
         s.y.size() == size_t(s.frames) * size_t(c.out);
}
constexpr const char* kBadSizes =
    "training data: a sequence's sizes do not match its frames and the network";
}  // namespace

TrainSummary Rnn::train(const std::vector<Sequence>& data, const TrainParams& p) {
  for (const Sequence& s : data)
    if (!fits(s, config())) throw Error(kBadSizes);
  if (data.empty()) throw Error("training data: no sequences");
  SequencesInMemory source(data);
  return train(source, p);
}

TrainSummary Rnn::train(SequenceSource& data, const TrainParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("training: " + err);
  const RnnConfig& c = config();
  if (!p.noise_per_input.empty() && int(p.noise_per_input.size()) != c.in)
    throw Error("training: noise_per_input must have one value per input");
  if (p.energy_weight > 0 && c.out % 3)
    throw Error("training: energy_weight needs outputs in groups of 3 (sensor vectors)");
  if (data.epoch_sequences() < 1) throw Error("training data: no sequences");
  torch::set_num_threads(p.threads);
  torch::manual_seed(p.seed);
  std::mt19937_64 rng(p.seed);

  torch::optim::Adam opt(impl_->net->parameters(), torch::optim::AdamOptions(p.lr));
  TrainSummary sum;
  int first_epoch = 0;
  auto cpu_gen = at::detail::getDefaultCPUGenerator();
  if (p.resume && !p.checkpoint.empty() && std::filesystem::exists(p.checkpoint)) {
    // weights, Adam moments, the epoch reached, both random generators: a resumed run continues
    // exactly as an uninterrupted one would
    try {
      torch::serialize::InputArchive ar;
      ar.load_from(p.checkpoint);
      torch::serialize::InputArchive net_ar, opt_ar;
      ar.read("net", net_ar);
      ar.read("adam", opt_ar);
      impl_->net->load(net_ar);
      opt.load(opt_ar);
      torch::Tensor epoch, steps, gen;
      ar.read("epoch", epoch);
      ar.read("steps", steps);
      try {  // older checkpoints have no first loss
        torch::Tensor first;
        ar.read("first_loss", first);
        sum.first_loss = first.item<double>();
      } catch (const c10::Error&) {
      }
      ar.read("torch_rng", gen);
      first_epoch = int(epoch.item<int64_t>());
      sum.steps = int(steps.item<int64_t>());
      cpu_gen.set_state(gen);
      torch::Tensor rng_bytes;
      ar.read("std_rng", rng_bytes);
      std::istringstream in(
          std::string(static_cast<const char*>(rng_bytes.data_ptr()), size_t(rng_bytes.numel())));
      in >> rng;
    } catch (const c10::Error& e) {
      throw Error(p.checkpoint + ": cannot resume: " + e.what_without_backtrace());
    }
  }
  sum.first_epoch = first_epoch;
  sum.epochs_done = first_epoch;
  const torch::Tensor energy_filter = filter_tensor(p.energy_filter);
  torch::Tensor noise;  // [in], broadcast over batch and time
  if (!p.noise_per_input.empty())
    noise = torch::from_blob(const_cast<float*>(p.noise_per_input.data()), {c.in}, torch::kFloat32)
                .clone();
  impl_->net->train();
  const int world = p.group ? p.group->world() : 1, rank = p.group ? p.group->rank() : 0;
  const int global_batch = p.batch * world;  // every rank draws all of it, trains on its slice
  std::vector<torch::Tensor> params = impl_->net->parameters();
  std::unique_ptr<GradientAverage> average;
  if (p.group) {
    broadcast_parameters(*p.group, params);  // one start, whatever the seeds
    average = std::make_unique<GradientAverage>(*p.group, params);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int steps_per_epoch = std::max(1, int(data.epoch_sequences() / global_batch));
  std::unique_ptr<Progress> bar;
  if (p.progress && rank == 0)
    bar = std::make_unique<Progress>("train", long(p.epochs - first_epoch) * steps_per_epoch);
  for (int e = first_epoch; e < p.epochs; ++e) {
    if (p.stop_after > 0 && e - first_epoch >= p.stop_after)
      break;  // a time-boxed session: resume later
    sum.epochs_done = e + 1;
    if (p.lr_final >
        0) {  // exponential decay from lr to lr_final over the epochs (set each epoch: resumable)
      const double lr =
          p.lr * std::pow(p.lr_final / p.lr, p.epochs > 1 ? double(e) / (p.epochs - 1) : 0.0);
      for (auto& g : opt.param_groups())
        static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    }
    data.begin_epoch(e);
    for (int k = 0; k < steps_per_epoch; ++k) {
      // a batch of equal-length random windows (the global one: the random streams stay in step)
      data.begin_step();
      std::vector<const Sequence*> pick;
      int w = p.padded ? 0 : p.window;
      for (int b = 0; b < global_batch; ++b) {
        pick.push_back(&data.pick(rng));
        if (!fits(*pick.back(), c)) throw Error(kBadSizes);
        w = p.padded ? std::max(w, pick.back()->frames) : std::min(w, pick.back()->frames);
      }
      w = std::min(w, p.window);
      std::vector<int> start(static_cast<size_t>(global_batch)), len(start.size());
      for (size_t b = 0; b < start.size(); ++b) {
        len[b] = std::min(w, pick[b]->frames);
        start[b] = std::uniform_int_distribution<int>(0, pick[b]->frames - len[b])(rng);
      }
      torch::Tensor X = torch::zeros({p.batch, w, c.in}), Y = torch::zeros({p.batch, w, c.out});
      torch::Tensor mask;  // [batch, w, 1]: 1 on real frames (padded windows only)
      if (p.padded) mask = torch::zeros({p.batch, w, 1});
      for (int b = 0; b < p.batch; ++b) {
        const size_t g = size_t(rank * p.batch + b);
        std::copy_n(pick[g]->x.data() + size_t(start[g]) * c.in, size_t(len[g]) * c.in,
                    X[b].data_ptr<float>());
        std::copy_n(pick[g]->y.data() + size_t(start[g]) * c.out, size_t(len[g]) * c.out,
                    Y[b].data_ptr<float>());
        if (mask.defined()) mask[b].narrow(0, 0, len[g]).fill_(1.0f);
      }
      if (noise.defined() || p.input_noise > 0) {  // drawn for the global batch, this rank's slice
        const torch::Tensor n =
            torch::randn({global_batch, w, c.in}).narrow(0, int64_t(rank) * p.batch, p.batch);
        X = X + (noise.defined() ? noise * n : p.input_noise * n);
      }
      opt.zero_grad();
      const torch::Tensor pred =
          std::get<0>(impl_->net->forward(X, first_state(impl_->net, Y.select(1, 0))));
      const torch::Tensor fit = mask.defined()
                                    ? masked_loss_of(p.loss, pred, Y, mask, p.accumulate_to)
                                    : loss_of(p.loss, pred, Y, p.accumulate_to);
      const torch::Tensor loss =
          p.energy_weight > 0
              ? fit + p.energy_weight * energy_ratio_loss(pred, Y, mask, p.energy_warmup,
                                                          energy_filter, p.energy_block)
              : fit;
      if (average) {  // the gradients averaged over the ranks while backward runs
        average->before_backward(pred);
        average->backward(loss);
      } else {
        loss.backward();
      }
      opt.step();
      const double l = loss.item<double>();
      if (sum.steps == 0) sum.first_loss = l;
      sum.last_loss = l;
      ++sum.steps;
      if (bar) bar->tick(1, fmt::format("epoch {} loss {:.3g}", e + 1, l));
    }
    if (p.on_epoch && rank == 0) {
      impl_->net->eval();
      const std::string line = p.on_epoch(e + 1);
      impl_->net->train();
      if (!line.empty()) std::fprintf(stderr, "\n  epoch %d: %s\n", e + 1, line.c_str());
    }
    if (!p.checkpoint.empty() && rank == 0) {
      try {
        torch::serialize::OutputArchive ar, net_ar, opt_ar;
        impl_->net->save(net_ar);
        opt.save(opt_ar);
        ar.write("net", net_ar);
        ar.write("adam", opt_ar);
        ar.write("epoch", torch::tensor(int64_t(e + 1)));
        ar.write("steps", torch::tensor(int64_t(sum.steps)));
        ar.write("first_loss", torch::tensor(sum.first_loss, torch::kFloat64));
        ar.write("torch_rng", cpu_gen.get_state());
        std::ostringstream out;
        out << rng;
        const std::string text = out.str();
        ar.write("std_rng", torch::from_blob(const_cast<char*>(text.data()), {int64_t(text.size())},
                                             torch::kInt8)
                                .clone());
        ar.save_to(p.checkpoint + ".tmp");
        std::filesystem::rename(p.checkpoint + ".tmp", p.checkpoint);
      } catch (const std::exception& ex) {
        throw Error(p.checkpoint + ": cannot write the checkpoint: " + ex.what());
      }
    }
  }
  if (bar) bar->done();
  impl_->net->eval();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

namespace {
// the sizes travel with the weights: torch's Module::load would silently take tensors of any shape
torch::Tensor config_tensor(const RnnConfig& c) {
  return torch::tensor({int64_t(c.in), int64_t(c.out), int64_t(c.hidden), int64_t(c.layers),
                        int64_t(c.input_linear), int64_t(c.kind), int64_t(c.init)});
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
      throw Error(path +
                  ": the network in the file has other sizes (in, out, hidden, layers, "
                  "input_linear, kind, init) than this one");
    impl_->net->load(ar);
  } catch (const c10::Error& e) {
    throw Error(path +
                ": cannot load the network (wrong file or sizes?): " + e.what_without_backtrace());
  }
  impl_->net->eval();
}

}  // namespace psp::nn

namespace psp::nn {

void Rnn::export_npz(const std::string& path) const {
  const RnnConfig& c = config();
  std::vector<io::NpyArray> arrays;
  arrays.push_back(io::npy_i32(
      "psp_net_config",
      {kNetFormat, c.in, c.out, c.hidden, c.layers, int(c.input_linear), int(c.kind), int(c.init)},
      {8}));
  for (const auto& kv : impl_->net->named_parameters()) {
    const torch::Tensor t = kv.value().detach().contiguous().to(torch::kFloat32);
    std::vector<std::int64_t> shape(t.sizes().begin(), t.sizes().end());
    arrays.push_back(io::npy_f32(
        kv.key(), std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel()), shape));
  }
  io::write_npz(path, arrays);
}

void Rnn::import_npz(const std::string& path) {
  const RnnConfig& c = config();
  std::map<std::string, io::NpyArray> arrays;
  for (io::NpyArray& a : io::read_npz(path)) arrays[a.name] = std::move(a);
  const auto cfg = arrays.find("psp_net_config");
  if (cfg == arrays.end())
    throw Error(path + ": psp_net_config: missing (not a network exported by psp?)");
  const RnnConfig f = decode_net_config(cfg->second, path);
  if (f.in != c.in || f.out != c.out || f.hidden != c.hidden || f.layers != c.layers ||
      f.input_linear != c.input_linear || f.kind != c.kind || f.init != c.init)
    throw Error(path +
                ": psp_net_config: the network in the file has other sizes (in, out, hidden, "
                "layers, input_linear, kind, init) than this one");
  torch::NoGradGuard no_grad;
  for (auto& kv : impl_->net->named_parameters()) {
    const auto it = arrays.find(kv.key());
    if (it == arrays.end()) throw Error(path + ": " + kv.key() + ": missing");
    const std::vector<std::int64_t> shape(kv.value().sizes().begin(), kv.value().sizes().end());
    if (it->second.shape != shape) throw Error(path + ": " + kv.key() + ": unexpected shape");
    const std::vector<double> v = io::npy_doubles(it->second, path);
    kv.value().copy_(torch::tensor(v, torch::kFloat64).reshape(shape).to(torch::kFloat32));
  }
}

}  // namespace psp::nn
