// Real-time inference of a trained network (nn/rnn.h blocks) with Eigen, without LibTorch.
//
// FastNet is the constant model (weights read from the .npz that Rnn::export_npz writes: LibTorch's
// own names and layouts, LSTM gates in PyTorch's order i, f, g, o); FastState is one stream's state
// and scratch space, sized once, so fast_step allocates nothing. Float32, like training.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "nn/rnn.h"

namespace psp::io {
struct NpyArray;
}

namespace psp::nn {

constexpr int kNetFormat = 1;  // psp_net_config[0]

using RowMatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct FastNet {
  RnnConfig config;
  RowMatF lin_in_w, lin_out_w;  // (hidden x in), (out x hidden)
  Eigen::VectorXf lin_in_b, lin_out_b;
  std::vector<RowMatF> w_ih, w_hh;       // per LSTM layer: (4H x in_l), (4H x H)
  std::vector<Eigen::VectorXf> b_gates;  // per layer: b_ih + b_hh (4H)
  std::vector<RowMatF> hidden_w;         // MLP hidden layers, or the init net's three layers
  std::vector<Eigen::VectorXf> hidden_b;
  std::vector<float> init_zero_state;  // InitKind::zero: the learned first (h, c), 2 L H
  long parameters() const;
};

struct FastState {
  Eigen::VectorXf h, c;   // (layers x hidden) each, layer-major
  Eigen::VectorXf gates;  // 4H scratch
  Eigen::VectorXf a, b;   // layer input / output scratch (max width)
  bool started = false;
};

/// Reads an exported network; throws psp::Error naming the file and the array that is wrong.
FastNet load_fast_net(const std::string& npz_path);
/// The sizes an exported network's `psp_net_config` array holds (load_fast_net, Rnn::import_npz);
/// psp::Error naming the file when it is malformed or of another format.
RnnConfig decode_net_config(const io::NpyArray& psp_net_config, const std::string& npz_path);
/// Rewrites an exported network with its float32 arrays as float16 (half the size; outputs change
/// by the rounding, ~1e-3 relative: docs/model-card.md). Already half: unchanged. Returns the
/// number of arrays converted; throws psp::Error naming the file.
int halve_network_file(const std::string& npz_path);
/// A state with every buffer allocated for `net`.
FastState make_state(const FastNet& net);
/// Starts a stream: zeros, or the init net on `init` (size out; InitKind::output needs it).
void fast_reset(const FastNet& net, FastState& s, const float* init = nullptr);
/// One frame: x (in) -> y (out). No allocation.
void fast_step(const FastNet& net, FastState& s, const float* x, float* y);
/// One frame of two streams of the same network (the tracker's mirrored pass): fast_step on each,
/// every weight read once for both (outputs equal fast_step's up to the summation order).
void fast_step_pair(const FastNet& net, FastState& s1, FastState& s2, const float* x1,
                    const float* x2, float* y1, float* y2);

}  // namespace psp::nn
