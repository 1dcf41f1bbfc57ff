#include "nn/fast_net.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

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

namespace {

// y_i = W x_i (+ y_i when `add`) for two streams, every weight row read once for both: the
// estimator's weights (~34 MB in float32) do not stay in cache, so a second stream through the
// same network costs far less than a second pass (docs/tracker.md, "Mirror averaging")
void matvec2(const RowMatF& W, const float* x1, const float* x2, float* y1, float* y2, bool add) {
  const int R = int(W.rows()), C = int(W.cols());
  for (int r = 0; r < R; ++r) {
    const float* w = W.data() + size_t(r) * size_t(C);
    float d1, d2;
#if defined(__AVX512F__)
    __m512 a = _mm512_setzero_ps(), b = _mm512_setzero_ps();
    for (int c = 0; c < C; c += 16) {
      const __mmask16 k = C - c >= 16 ? __mmask16(0xffff) : __mmask16((1u << (C - c)) - 1);
      const __m512 wv = _mm512_maskz_loadu_ps(k, w + c);
      a = _mm512_fmadd_ps(wv, _mm512_maskz_loadu_ps(k, x1 + c), a);
      b = _mm512_fmadd_ps(wv, _mm512_maskz_loadu_ps(k, x2 + c), b);
    }
    d1 = _mm512_reduce_add_ps(a);
    d2 = _mm512_reduce_add_ps(b);
#else
    const Eigen::Map<const Eigen::VectorXf> wr(w, C);
    d1 = wr.dot(Eigen::Map<const Eigen::VectorXf>(x1, C));
    d2 = wr.dot(Eigen::Map<const Eigen::VectorXf>(x2, C));
#endif
    y1[r] = add ? y1[r] + d1 : d1;
    y2[r] = add ? y2[r] + d2 : d2;
  }
}

// y_i = W x_i (+ y_i) for k = 1 or 2 streams; one stream: Eigen's product, as it always was
void matvec(const RowMatF& W, int k, const float* const* x, float* const* y, bool add) {
  if (k == 2) return matvec2(W, x[0], x[1], y[0], y[1], add);
  const Eigen::Map<const Eigen::VectorXf> xv(x[0], W.cols());
  Eigen::Map<Eigen::VectorXf> yv(y[0], W.rows());
  if (add)
    yv.noalias() += W * xv;
  else
    yv.noalias() = W * xv;
}

// fast_step for k streams of one network (k = 1 or 2)
void step_streams(const FastNet& n, int k, FastState* const* s, const float* const* x_in,
                  float* const* y_out) {
  const RnnConfig& c = n.config;
  const int H = c.hidden;
  const float* in[2];
  float* out[2];
  auto bind = [&](auto&& src, auto&& dst) {  // in / out pointers of every stream
    for (int i = 0; i < k; ++i) {
      in[i] = src(*s[i], i);
      out[i] = dst(*s[i], i);
    }
  };
  if (c.kind == NetKind::mlp) {
    // ping-pong between the two scratch vectors; dropout is identity at inference
    for (int i = 0; i < k; ++i)
      s[i]->a.head(c.in) = Eigen::Map<const Eigen::VectorXf>(x_in[i], c.in);
    for (size_t l = 0; l < n.hidden_w.size(); ++l) {
      bind([](FastState& t, int) { return t.a.data(); },
           [](FastState& t, int) { return t.b.data(); });
      matvec(n.hidden_w[l], k, in, out, false);
      for (int i = 0; i < k; ++i) {
        s[i]->b.head(H) = (s[i]->b.head(H) + n.hidden_b[l]).cwiseMax(0.0f);
        s[i]->a.head(H) = s[i]->b.head(H);
      }
    }
    bind([](FastState& t, int) { return t.a.data(); }, [&](FastState&, int i) { return y_out[i]; });
    matvec(n.lin_out_w, k, in, out, false);
    for (int i = 0; i < k; ++i) Eigen::Map<Eigen::VectorXf>(y_out[i], c.out) += n.lin_out_b;
    return;
  }
  for (int i = 0; i < k; ++i)
    if (!s[i]->started) fast_reset(n, *s[i]);  // zeros or the learned zero-init state
  if (c.input_linear) {
    bind([&](FastState&, int i) { return x_in[i]; }, [](FastState& t, int) { return t.a.data(); });
    matvec(n.lin_in_w, k, in, out, false);
    for (int i = 0; i < k; ++i) s[i]->a.head(H) = (s[i]->a.head(H) + n.lin_in_b).cwiseMax(0.0f);
  } else {
    for (int i = 0; i < k; ++i)
      s[i]->a.head(c.in) = Eigen::Map<const Eigen::VectorXf>(x_in[i], c.in);
  }
  for (int l = 0; l < c.layers; ++l) {
    bind([](FastState& t, int) { return t.a.data(); },
         [](FastState& t, int) { return t.gates.data(); });
    matvec(n.w_ih[size_t(l)], k, in, out, false);
    bind([&](FastState& t, int) { return t.h.data() + l * H; },
         [](FastState& t, int) { return t.gates.data(); });
    matvec(n.w_hh[size_t(l)], k, in, out, true);
    for (int i = 0; i < k; ++i) {
      FastState& t = *s[i];
      auto h = t.h.segment(l * H, H);
      auto cc = t.c.segment(l * H, H);
      t.gates += n.b_gates[size_t(l)];
      // PyTorch gate order: input, forget, cell, output; Eigen's vectorised logistic and tanh
      // (the scalar std::exp / std::tanh loop was a seventh of an estimator frame)
      auto ifg = t.gates.head(2 * H).array();
      ifg = ifg.logistic();
      auto g = t.gates.segment(2 * H, H).array();
      g = g.tanh();
      auto o = t.gates.segment(3 * H, H).array();
      o = o.logistic();
      cc.array() = t.gates.segment(H, H).array() * cc.array() + t.gates.head(H).array() * g;
      h.array() = o * cc.array().tanh();
      t.a.head(H) = h;
    }
  }
  bind([](FastState& t, int) { return t.a.data(); }, [&](FastState&, int i) { return y_out[i]; });
  matvec(n.lin_out_w, k, in, out, false);
  for (int i = 0; i < k; ++i) Eigen::Map<Eigen::VectorXf>(y_out[i], c.out) += n.lin_out_b;
}

}  // namespace

void fast_step(const FastNet& n, FastState& s, const float* x, float* y) {
  FastState* st[1] = {&s};
  step_streams(n, 1, st, &x, &y);
}

void fast_step_pair(const FastNet& n, FastState& s1, FastState& s2, const float* x1,
                    const float* x2, float* y1, float* y2) {
  FastState* st[2] = {&s1, &s2};
  const float* x[2] = {x1, x2};
  float* y[2] = {y1, y2};
  step_streams(n, 2, st, x, y);
}

}  // namespace psp::nn
