#include "nn/features.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "core/error.h"
#include "io/npz.h"

namespace psp::nn {

namespace {
std::vector<float> floats(const io::NpyArray& a, const std::string& file) {
  if (a.dtype != "<f4") throw Error(file + ": " + a.name + " is not float32");
  std::vector<float> v(a.bytes.size() / 4);
  std::memcpy(v.data(), a.bytes.data(), v.size() * 4);
  return v;
}
}  // namespace

Sequence ra_sequence_from_npz(const std::string& path) {
  std::map<std::string, io::NpyArray> arr;
  for (auto& a : io::read_npz(path)) arr[a.name] = std::move(a);
  for (const char* k : {"tgt_imu_acc", "tmpl_imu_acc", "tgt_bone_lengths"})
    if (!arr.count(k)) throw Error(path + ": no array " + k + " (not a psp synth file?)");
  const std::vector<float> tgt = floats(arr["tgt_imu_acc"], path), tmpl = floats(arr["tmpl_imu_acc"], path);
  const std::vector<float> b = floats(arr["tgt_bone_lengths"], path);
  if (tgt.size() != tmpl.size() || tgt.size() % 18 || b.size() != 23) throw Error(path + ": unexpected array shapes");
  Sequence s;
  s.frames = int(tgt.size() / 18);
  s.x.reserve(size_t(s.frames) * 41);
  for (int t = 0; t < s.frames; ++t) {
    for (int k = 0; k < 18; ++k) s.x.push_back(tgt[size_t(t) * 18 + size_t(k)] / kAccScale);
    s.x.insert(s.x.end(), b.begin(), b.end());
    for (int k = 0; k < 18; ++k) s.y.push_back(tmpl[size_t(t) * 18 + size_t(k)] / kAccScale);
  }
  return s;
}

std::vector<float> ra_identity_prediction(const Sequence& s) {
  std::vector<float> p;
  p.reserve(size_t(s.frames) * 18);
  for (int t = 0; t < s.frames; ++t) p.insert(p.end(), s.x.begin() + long(t) * 41, s.x.begin() + long(t) * 41 + 18);
  return p;
}

std::vector<double> ra_rmse_per_imu(const Sequence& s, const std::vector<float>& pred) {
  std::vector<double> e(6, 0.0);
  for (int t = 0; t < s.frames; ++t)
    for (int k = 0; k < 18; ++k) {
      const double d = (pred[size_t(t) * 18 + size_t(k)] - s.y[size_t(t) * 18 + size_t(k)]) * kAccScale;
      e[size_t(k / 3)] += d * d;
    }
  for (double& v : e) v = std::sqrt(v / std::max(1, s.frames));
  return e;
}

std::vector<std::string> npz_files(const std::string& dir) {
  std::vector<std::string> f;
  if (!std::filesystem::is_directory(dir)) return f;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".npz") f.push_back(e.path().string());
  std::sort(f.begin(), f.end());
  return f;
}

}  // namespace psp::nn
