#include "nn/fast_net.h"

#include <cmath>
#include <cstring>
#include <map>

#include "core/error.h"
#include "core/half.h"
#include "io/npz.h"

namespace psp::nn {

namespace {

using Arrays = std::map<std::string, io::NpyArray>;

const io::NpyArray& need(const Arrays& a, const std::string& name, const std::string& file,
                         std::vector<std::int64_t> shape) {
  const auto it = a.find(name);
  if (it == a.end()) throw Error(file + ": " + name + ": missing (not a network exported by psp?)");
  if (it->second.dtype != "<f4" && it->second.dtype != "<f2")
    throw Error(file + ": " + name + ": not float32 or float16");
  if (it->second.shape != shape) throw Error(file + ": " + name + ": unexpected shape");
  return it->second;
}

// n floats of a float32 or float16 (psp shrink-models) array
void floats(const io::NpyArray& x, size_t n, float* out) {
  if (x.dtype == "<f4") {
    std::memcpy(out, x.bytes.data(), n * 4);
    return;
  }
  for (size_t i = 0; i < n; ++i) {
    std::uint16_t h;
    std::memcpy(&h, x.bytes.data() + 2 * i, 2);
    out[i] = half_to_float(h);
  }
}

RowMatF matrix(const Arrays& a, const std::string& name, const std::string& file, int rows,
               int cols) {
  RowMatF m(rows, cols);
  floats(need(a, name, file, {rows, cols}), size_t(rows) * size_t(cols), m.data());
  return m;
}

Eigen::VectorXf vector(const Arrays& a, const std::string& name, const std::string& file, int n) {
  Eigen::VectorXf v(n);
  floats(need(a, name, file, {n}), size_t(n), v.data());
  return v;
}

// the init net (digest 1.1) on y0, into s.h / s.c
void init_state(const FastNet& n, FastState& s, const float* y0) {
  const RnnConfig& c = n.config;
  Eigen::VectorXf z0 = n.hidden_w[0] * Eigen::Map<const Eigen::VectorXf>(y0, c.out) + n.hidden_b[0];
  z0 = z0.cwiseMax(0.0f);
  Eigen::VectorXf z1 = (n.hidden_w[1] * z0 + n.hidden_b[1]).cwiseMax(0.0f);
  const Eigen::VectorXf z2 = n.hidden_w[2] * z1 + n.hidden_b[2];
  const int hl = c.layers * c.hidden;
  s.h = z2.head(hl);
  s.c = z2.tail(hl);
}

}  // namespace

long FastNet::parameters() const {
  long n = lin_in_w.size() + lin_in_b.size() + lin_out_w.size() + lin_out_b.size();
  for (size_t k = 0; k < w_ih.size(); ++k)
    n += w_ih[k].size() + w_hh[k].size() + 2 * b_gates[k].size();
  for (size_t k = 0; k < hidden_w.size(); ++k) n += hidden_w[k].size() + hidden_b[k].size();
  return n;
}

RnnConfig decode_net_config(const io::NpyArray& x, const std::string& path) {
  if (x.dtype != "<i4" || x.bytes.size() != 8 * 4)
    throw Error(path + ": psp_net_config: missing or malformed (not a network exported by psp?)");
  std::int32_t v[8];
  std::memcpy(v, x.bytes.data(), sizeof v);
  if (v[0] != kNetFormat)
    throw Error(path + ": psp_net_config: format " + std::to_string(v[0]) + " is not supported");
  RnnConfig c;
  c.in = v[1], c.out = v[2], c.hidden = v[3], c.layers = v[4], c.input_linear = v[5] != 0;
  c.kind = NetKind(v[6]), c.init = InitKind(v[7]);
  std::string err;
  if (!c.validate(&err) || v[6] < 0 || v[6] > 1 || v[7] < 0 || v[7] > 2)
    throw Error(path + ": psp_net_config: " + err);
  return c;
}

FastNet load_fast_net(const std::string& path) {
  Arrays a;
  for (auto& x : io::read_npz(path)) a[x.name] = std::move(x);
  const auto it = a.find("psp_net_config");
  if (it == a.end())
    throw Error(path + ": psp_net_config: missing or malformed (not a network exported by psp?)");
  FastNet n;
  n.config = decode_net_config(it->second, path);
  const RnnConfig& c = n.config;
  const int H = c.hidden;
  if (c.kind == NetKind::mlp) {
    int w = c.in;
    for (int k = 0; k < c.layers; ++k, w = H) {
      n.hidden_w.push_back(matrix(a, "mlp" + std::to_string(k) + ".weight", path, H, w));
      n.hidden_b.push_back(vector(a, "mlp" + std::to_string(k) + ".bias", path, H));
    }
    n.lin_out_w = matrix(a, "lin_out.weight", path, c.out, w);
    n.lin_out_b = vector(a, "lin_out.bias", path, c.out);
    return n;
  }
  if (c.input_linear) {
    n.lin_in_w = matrix(a, "lin_in.weight", path, H, c.in);
    n.lin_in_b = vector(a, "lin_in.bias", path, H);
  }
  for (int l = 0; l < c.layers; ++l) {
    const std::string s = std::to_string(l);
    const int in_l = l == 0 ? (c.input_linear ? H : c.in) : H;
    n.w_ih.push_back(matrix(a, "lstm.weight_ih_l" + s, path, 4 * H, in_l));
    n.w_hh.push_back(matrix(a, "lstm.weight_hh_l" + s, path, 4 * H, H));
    n.b_gates.push_back(vector(a, "lstm.bias_ih_l" + s, path, 4 * H) +
                        vector(a, "lstm.bias_hh_l" + s, path, 4 * H));
  }
  n.lin_out_w = matrix(a, "lin_out.weight", path, c.out, H);
  n.lin_out_b = vector(a, "lin_out.bias", path, c.out);
  if (c.init != InitKind::none) {
    const int hl = H * c.layers;
    n.hidden_w = {matrix(a, "init0.weight", path, H, c.out), matrix(a, "init1.weight", path, hl, H),
                  matrix(a, "init2.weight", path, 2 * hl, hl)};
    n.hidden_b = {vector(a, "init0.bias", path, H), vector(a, "init1.bias", path, hl),
                  vector(a, "init2.bias", path, 2 * hl)};
    if (c.init == InitKind::zero) {
      FastState s = make_state(n);
      const std::vector<float> zero(size_t(c.out), 0.0f);
      init_state(n, s, zero.data());
      n.init_zero_state.assign(s.h.data(), s.h.data() + hl);
      n.init_zero_state.insert(n.init_zero_state.end(), s.c.data(), s.c.data() + hl);
    }
  }
  return n;
}

int halve_network_file(const std::string& path) {
  load_fast_net(path);  // a network psp can read, before anything is rewritten
  std::vector<io::NpyArray> arrays = io::read_npz(path);
  int converted = 0;
  for (io::NpyArray& x : arrays) {
    if (x.dtype != "<f4") continue;
    std::vector<unsigned char> half(x.bytes.size() / 2);
    for (size_t i = 0; i < half.size() / 2; ++i) {
      float f;
      std::memcpy(&f, x.bytes.data() + 4 * i, 4);
      const std::uint16_t h = float_to_half(f);
      std::memcpy(half.data() + 2 * i, &h, 2);
    }
    x.dtype = "<f2";
    x.bytes = std::move(half);
    ++converted;
  }
  if (converted) io::write_npz(path, arrays);
  return converted;
}

FastState make_state(const FastNet& n) {
  const RnnConfig& c = n.config;
  FastState s;
  const int width = std::max({c.in, c.hidden, c.out});
  s.h = Eigen::VectorXf::Zero(c.layers * c.hidden);
  s.c = Eigen::VectorXf::Zero(c.layers * c.hidden);
  s.gates = Eigen::VectorXf::Zero(4 * c.hidden);
  s.a = Eigen::VectorXf::Zero(width);
  s.b = Eigen::VectorXf::Zero(width);
  return s;
}

void fast_reset(const FastNet& n, FastState& s, const float* init) {
  const RnnConfig& c = n.config;
  s.h.setZero();
  s.c.setZero();
  s.started = true;
  if (c.kind == NetKind::mlp || c.init == InitKind::none) return;
  if (c.init == InitKind::zero) {
    const int hl = c.layers * c.hidden;
    s.h = Eigen::Map<const Eigen::VectorXf>(n.init_zero_state.data(), hl);
    s.c = Eigen::Map<const Eigen::VectorXf>(n.init_zero_state.data() + hl, hl);
    return;
  }
  if (!init) throw Error("network stream: this network needs its first output (init)");
  init_state(n, s, init);
}

void fast_step(const FastNet& n, FastState& s, const float* x_in, float* y_out) {
  const RnnConfig& c = n.config;
  const Eigen::Map<const Eigen::VectorXf> x(x_in, c.in);
  Eigen::Map<Eigen::VectorXf> y(y_out, c.out);
  const int H = c.hidden;
  if (c.kind == NetKind::mlp) {
    // ping-pong between the two scratch vectors; dropout is identity at inference
    s.a.head(c.in) = x;
    int w = c.in;
    for (size_t k = 0; k < n.hidden_w.size(); ++k, w = H) {
      s.b.head(H).noalias() = n.hidden_w[k] * s.a.head(w);
      s.b.head(H) = (s.b.head(H) + n.hidden_b[k]).cwiseMax(0.0f);
      s.a.head(H) = s.b.head(H);
    }
    y.noalias() = n.lin_out_w * s.a.head(w);
    y += n.lin_out_b;
    return;
  }
  if (!s.started) fast_reset(n, s);  // zeros or the learned zero-init state
  int w;
  if (c.input_linear) {
    s.a.head(H).noalias() = n.lin_in_w * x;
    s.a.head(H) = (s.a.head(H) + n.lin_in_b).cwiseMax(0.0f);
    w = H;
  } else {
    s.a.head(c.in) = x;
    w = c.in;
  }
  for (int l = 0; l < c.layers; ++l) {
    auto h = s.h.segment(l * H, H);
    auto cc = s.c.segment(l * H, H);
    s.gates.noalias() = n.w_ih[size_t(l)] * s.a.head(w);
    s.gates.noalias() += n.w_hh[size_t(l)] * h;
    s.gates += n.b_gates[size_t(l)];
    // PyTorch gate order: input, forget, cell, output; Eigen's vectorised logistic and tanh (the
    // scalar std::exp / std::tanh loop was a seventh of an estimator frame)
    auto ifg = s.gates.head(2 * H).array();
    ifg = ifg.logistic();
    auto g = s.gates.segment(2 * H, H).array();
    g = g.tanh();
    auto o = s.gates.segment(3 * H, H).array();
    o = o.logistic();
    cc.array() = s.gates.segment(H, H).array() * cc.array() + s.gates.head(H).array() * g;
    h.array() = o * cc.array().tanh();
    s.a.head(H) = h;
    w = H;
  }
  y.noalias() = n.lin_out_w * s.a.head(H);
  y += n.lin_out_b;
}

}  // namespace psp::nn
