// The recurrent building block of every PSP network (digest 1.1, PIP/PNP "RNN" block):
//   [Linear(in -> H) -> ReLU -> Dropout]  ->  LSTM(H, L layers, unidirectional)  ->  Linear(H -> out)
// LibTorch stays inside src/nn/*.cpp: this header has none (each torch TU costs ~15 s to compile).
//
// Data layout: a sequence is T frames of `in` floats, frame-major (T x in); outputs T x out.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace psp::nn {

struct RnnConfig {
  int in = 0, out = 0;
  int hidden = 256;          // the papers use 256 (PIP) to 512 (PSP's R_a / R_v)
  int layers = 2;
  double dropout = 0.2;      // digest 1.1
  bool input_linear = true;  // PNP's input_linear flag
  bool validate(std::string* error) const;
};

/// One training sequence: inputs (T x in) and targets (T x out), row-major floats.
struct Sequence {
  int frames = 0;
  std::vector<float> x, y;
};

struct TrainParams {
  int epochs = 50;
  int batch = 16;             // sequences per step
  int window = 200;           // frames per training window (random crops)
  double lr = 1e-3;           // Adam
  double input_noise = 0.0;   // Gaussian augmentation on the inputs (std)
  std::uint64_t seed = 1;
  int threads = 2;            // torch threads for training (deps_eval 1)
  std::string checkpoint;     // written after every epoch (weights, Adam state, RNGs, epoch) if set
  bool resume = false;        // continue from `checkpoint` if it exists
  bool progress = true;       // a progress bar on stderr
  bool validate(std::string* error) const;
};

struct TrainSummary {
  int steps = 0;
  int first_epoch = 0;        // > 0 when resumed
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
  /// Whole-sequence inference (eval mode): T x in -> T x out.
  std::vector<float> run(const std::vector<float>& x, int frames) const;
  /// One frame through a stream's state (eval mode, 1 thread recommended): in -> out.
  void step(RnnStream& stream, const float* x, float* y) const;
  /// Adam on the MSE of the outputs, over random windows of the sequences.
  TrainSummary train(const std::vector<Sequence>& data, const TrainParams& params);
  /// Saves / loads the weights (TorchScript archive of named tensors); throws psp::Error.
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Sets LibTorch's thread count (1 for real-time inference, 2 for training).
void set_threads(int n);

}  // namespace psp::nn
