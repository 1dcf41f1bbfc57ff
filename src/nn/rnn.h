// The building blocks of every PSP network (digest 1.1):
//   RNN block:  [Linear(in -> H) -> ReLU -> Dropout]  ->  LSTM(H, L layers, unidirectional)  ->
//   Linear(H -> out) RNN with initialisation: the same, with (h0, c0) regressed from a known first
//   output by
//     Linear(out -> H) -> ReLU -> Linear(H -> H L) -> ReLU -> Linear(H L -> 2 L H) (digest 1.1);
//   MLP (PNP's fictitious-acceleration net PL-A, digest 1.5): in -> [H -> ReLU -> Dropout] x L ->
//   out.
// Training (this class, LibTorch) is separate from real-time inference (nn/fast_net.h, Eigen): a
// trained network is exported as an .npz of named float32 arrays that both can read.
// LibTorch stays inside src/nn/*.cpp: this header has none (each torch TU costs ~15 s to compile).
//
// Data layout: a sequence is T frames of `in` floats, frame-major (T x in); outputs T x out.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace psp::nn {

enum class NetKind { lstm, mlp };
/// Where an RNN-with-initialisation gets its first state from: none (zeros), the known output at
/// the first frame (PIP rnn1, PNP PL-s1) or a zero vector through the learned init net (PIP rnn4).
enum class InitKind { none, output, zero };

struct RnnConfig {
  NetKind kind = NetKind::lstm;
  InitKind init = InitKind::none;
  int in = 0, out = 0;
  int hidden = 256;  // the papers use 256 (PIP) to 512 (PSP's R_a / R_v)
  int layers = 2;
  double dropout = 0.2;      // digest 1.1
  bool input_linear = true;  // PNP's input_linear flag
  bool validate(std::string* error) const;
};

/// Training losses (digest 1.3/1.4): L2, binary cross-entropy on logits (contacts), and the
/// accumulated velocity loss: sum over n in {1, 3, 9, 27} of the squared error of n-frame sums.
enum class Loss { mse, bce, accumulated };

/// One training sequence: inputs (T x in) and targets (T x out), row-major floats.
struct Sequence {
  int frames = 0;
  std::vector<float> x, y;
};

class ProcessGroup;    // nn/distributed.h
class SequenceSource;  // nn/sequence_source.h

struct TrainParams {
  int epochs = 50;
  int batch = 16;    // sequences per step
  int window = 200;  // frames per training window (random crops), at most the batch's
                     // shortest sequence (one length per batch: docs/nn.md) unless `padded`
  /// Windows of up to `window` frames from every clip whatever the batch's shortest: a clip
  /// shorter than the batch's window is padded at its end and masked out of the loss (the LSTM is
  /// causal, so the padding never reaches a real frame). false: the cropping above, kept so that
  /// the shipped networks' runs reproduce.
  bool padded = false;
  /// Loss::accumulated sums over n = 1, 3, 9, ... frames up to this (TransPose Eq. 8: 27); 81 or
  /// 243 penalise the drift of 1.35 or 4 s, which needs windows that long (`padded`).
  int accumulate_to = 27;
  /// > 0 (padded windows, outputs in groups of 3, e.g. the kinematic network's five leaf sensors):
  /// adds this times the squared errors of the log energy ratios the stature estimate reads, per
  /// window and group after `energy_warmup` frames (docs/shape.md "How it works" 2, nn::
  /// energy_ratio_loss). The MSE alone lets the predicted amplitude err differently per motion.
  double energy_weight = 0;
  int energy_warmup = 60;  // 1 s at 60 Hz: the estimate's warm-up
  /// If set: a causal FIR (its impulse response, e.g. core/biquad.h band_pass_impulse) applied
  /// within each window to prediction and target before their energies, for a network whose
  /// output the estimate band-passes (the full-band kinematic network).
  std::vector<float> energy_filter;
  /// Frames summed into one before the energies (after the filter): > 1 for a velocity network,
  /// whose n-frame sums are displacements (a shrunk velocity is a shrunk path, docs/tracker.md).
  int energy_block = 1;
  double lr = 1e-3;     // Adam
  double lr_final = 0;  // > 0: the learning rate decays exponentially to this by the last epoch
  double input_noise = 0.0;            // Gaussian augmentation on the inputs (std)
  std::vector<float> noise_per_input;  // if set (size in): a std per input, replaces input_noise
  Loss loss = Loss::mse;
  std::uint64_t seed = 1;
  int threads = 2;         // torch threads for training (deps_eval 1)
  std::string checkpoint;  // written after every epoch (weights, Adam state, RNGs, epoch) if set
  bool resume = false;     // continue from `checkpoint` if it exists
  int stop_after = 0;      // > 0: stop after this many epochs of this run (resume later)
  bool progress = true;    // a progress bar on stderr
  /// Data parallel (nn/distributed.h): every rank holds the same `data` and draws the same global
  /// batch of batch x world windows, trains on its own slice of `batch`, and the gradients are
  /// averaged before each step, so the weights equal one process's with batch x world (dropout
  /// aside); rank 0 writes the checkpoint, reports and validates. Not owned.
  ProcessGroup* group = nullptr;
  /// Called after every epoch (network in eval mode): validation; the text goes to the progress
  /// line.
  std::function<std::string(int epoch)> on_epoch;
  bool validate(std::string* error) const;
};

struct TrainSummary {
  int steps = 0;
  int first_epoch = 0;  // > 0 when resumed
  int epochs_done = 0;  // epochs completed in all (== params.epochs when finished)
  double first_loss = 0, last_loss = 0, seconds = 0;
  std::string brief() const;
};

/// Per-stream recurrent state (h, c of every layer), for step-by-step inference.
struct RnnStream {
  std::vector<float> h, c;  // (layers x hidden) each
  bool started = false;
};

/// A network: owns its LibTorch module (the weights are the constant model; streams hold state).
class Rnn {
 public:
  explicit Rnn(const RnnConfig& config, std::uint64_t seed = 1);
  ~Rnn();
  Rnn(const Rnn&) = delete;
  Rnn& operator=(const Rnn&) = delete;

  const RnnConfig& config() const;
  /// Whole-sequence inference (eval mode): T x in -> T x out; `init` (size out) for
  /// InitKind::output.
  std::vector<float> run(const std::vector<float>& x, int frames,
                         const float* init = nullptr) const;
  /// Starts a stream (the init net's state when the config has one; `init` as for run).
  void reset(RnnStream& stream, const float* init = nullptr) const;
  /// One frame through a stream's state (eval mode, 1 thread recommended): in -> out.
  void step(RnnStream& stream, const float* x, float* y) const;
  /// Adam on the loss of the outputs, over random windows of the sequences (all in memory).
  TrainSummary train(const std::vector<Sequence>& data, const TrainParams& params);
  /// The same over windows of a source (nn/sequence_source.h: in memory or streamed).
  TrainSummary train(SequenceSource& data, const TrainParams& params);
  /// Saves / loads the weights (TorchScript archive of named tensors); throws psp::Error.
  void save(const std::string& path) const;
  void load(const std::string& path);
  /// Writes the weights as an .npz of float32 arrays plus `psp_net_config` (int32), the format
  /// nn/fast_net.h reads without LibTorch.
  void export_npz(const std::string& path) const;
  /// Takes the weights of an export_npz file (float32, or float16 from `psp shrink-models`): a
  /// shipped network to fine-tune. psp::Error naming the file if its sizes or arrays differ.
  void import_npz(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The band-energy term of TrainParams::energy_weight on one whole sequence (frames x out, out a
/// multiple of 3, row-major): the mean squared error of the log energy ratios (rnn.cpp), 0 for a
/// sequence of fewer than warmup + 60 frames; `filter`, `block` as TrainParams::energy_filter,
/// energy_block. For reports and tests; throws on bad sizes.
double energy_ratio_error(const std::vector<float>& pred, const std::vector<float>& y, int frames,
                          int out, int warmup = 60, const std::vector<float>& filter = {},
                          int block = 1);

/// Sets LibTorch's thread count (1 for real-time inference, 2 for training).
void set_threads(int n);

}  // namespace psp::nn
