#include "synth/synth_clip.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.h"
#include "core/flat.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "io/npz.h"

namespace psp::synth {

namespace {

using body::kNumJoints;
using Arrays = std::map<std::string, io::NpyArray>;

std::vector<float> floats(const Arrays& a, const std::string& key, const std::string& file,
                          size_t per_frame, int* frames) {
  const auto it = a.find(key);
  if (it == a.end()) throw Error(file + ": " + key + ": missing (not a psp synth file?)");
  if (it->second.dtype != "<f4") throw Error(file + ": " + key + ": not float32");
  std::vector<float> v(it->second.bytes.size() / 4);
  std::memcpy(v.data(), it->second.bytes.data(), v.size() * 4);
  if (frames) {
    if (v.size() % per_frame)
      throw Error(file + ": " + key + ": size is not a multiple of " + std::to_string(per_frame));
    const int n = int(v.size() / per_frame);
    if (*frames >= 0 && n != *frames)
      throw Error(file + ": " + key + ": frame count differs from the other arrays");
    *frames = n;
  } else if (v.size() != per_frame) {
    throw Error(file + ": " + key + ": expected " + std::to_string(per_frame) + " values");
  }
  return v;
}

std::vector<ImuFrame> imu(const Arrays& a, const std::string& prefix, const std::string& file,
                          int* n) {
  const auto ori = floats(a, prefix + "imu_ori", file, 54, n),
             acc = floats(a, prefix + "imu_acc", file, 18, n),
             gyr = floats(a, prefix + "imu_gyro", file, 18, n);
  std::vector<ImuFrame> f(static_cast<size_t>(*n));
  for (int t = 0; t < *n; ++t)
    for (int k = 0; k < kImus; ++k) {
      f[size_t(t)].R_mb[size_t(k)] = mat_from(&ori[size_t(t) * 54 + size_t(k) * 9]);
      f[size_t(t)].acc_m[size_t(k)] = vec_from(&acc[size_t(t) * 18 + size_t(k) * 3]);
      f[size_t(t)].gyro_m[size_t(k)] = vec_from(&gyr[size_t(t) * 18 + size_t(k) * 3]);
    }
  return f;
}

std::vector<std::array<Vec3, kNumJoints>> joints(const Arrays& a, const std::string& key,
                                                 const std::string& file, int* n) {
  const auto v = floats(a, key, file, 72, n);
  std::vector<std::array<Vec3, kNumJoints>> out(static_cast<size_t>(*n));
  for (int t = 0; t < *n; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      out[size_t(t)][size_t(j)] = vec_from(&v[size_t(t) * 72 + size_t(j) * 3]);
  return out;
}

}  // namespace

SynthClip load_synth_clip(const std::string& path) {
  return decode_synth_clip(io::read_npz(path), path);
}

SynthClip decode_synth_clip(std::vector<io::NpyArray> arrays, const std::string& path) {
  Arrays a;
  for (auto& x : arrays) a[x.name] = std::move(x);
  SynthClip c;
  c.path = path;
  int n = -1;
  c.fps = floats(a, "fps", path, 1, nullptr)[0];
  if (!(c.fps > 0)) throw Error(path + ": fps: not positive");
  c.tgt_imu = imu(a, "tgt_", path, &n);
  c.tmpl_imu = imu(a, "tmpl_", path, &n);
  const auto pos = floats(a, "tmpl_imu_pos", path, 18, &n);
  const auto r6 = floats(a, "pose_r6d", path, 144, &n);
  c.frames = n;
  c.tmpl_imu_pos.resize(size_t(n));
  c.R_local.resize(size_t(n));
  for (int t = 0; t < n; ++t) {
    for (int k = 0; k < kImus; ++k)
      c.tmpl_imu_pos[size_t(t)][size_t(k)] = vec_from(&pos[size_t(t) * 18 + size_t(k) * 3]);
    for (int j = 0; j < kNumJoints; ++j) {
      Vec6 r;
      for (int q = 0; q < 6; ++q) r[q] = r6[size_t(t) * 144 + size_t(j) * 6 + size_t(q)];
      c.R_local[size_t(t)][size_t(j)] = matrix_from_r6d(r);
    }
  }
  c.tmpl_joints_r = joints(a, "tmpl_joints_r", path, &n);
  c.tgt_joints_r = joints(a, "tgt_joints_r", path, &n);
  c.tmpl_vel_r = joints(a, "tmpl_vel_r", path, &n);
  c.tgt_vel_r = joints(a, "tgt_vel_r", path, &n);
  const auto tr = floats(a, "tgt_trans", path, 3, &n);
  for (int t = 0; t < n; ++t) c.tgt_trans.push_back(vec_from(&tr[size_t(t) * 3]));
  const auto it = a.find("contact");
  if (it == a.end() || it->second.dtype != "|u1" || it->second.bytes.size() != size_t(n) * 4)
    throw Error(path + ": contact: missing or not N x 4 uint8");
  c.foot_contact.resize(size_t(n));
  for (int t = 0; t < n; ++t) {
    const unsigned char* q = &it->second.bytes[size_t(t) * 4];  // L heel, L toe, R heel, R toe
    c.foot_contact[size_t(t)] = {float(q[0] || q[1]), float(q[2] || q[3])};
  }
  const auto tb = floats(a, "tgt_bone_lengths", path, 23, nullptr),
             mb = floats(a, "tmpl_bone_lengths", path, 23, nullptr);
  std::copy(tb.begin(), tb.end(), c.tgt_b.begin());
  std::copy(mb.begin(), mb.end(), c.tmpl_b.begin());
  c.tgt_height = floats(a, "tgt_height", path, 1, nullptr)[0];
  return c;
}

std::vector<SynthClip> load_synth_clips(const std::vector<std::string>& files,
                                        const std::string& what) {
  std::vector<SynthClip> clips(files.size());
  Progress bar("load " + what, long(files.size()));
  std::atomic<size_t> next{0};
  std::exception_ptr fail;
  std::mutex m;
  auto work = [&] {
    for (size_t i; (i = next++) < files.size();) {
      try {
        clips[i] = load_synth_clip(files[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!fail) fail = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      bar.tick();
    }
  };
  std::thread a(work), b(work);
  a.join();
  b.join();
  bar.done();
  if (fail) std::rethrow_exception(fail);
  return clips;
}

namespace {

nlohmann::json read_manifest(const std::filesystem::path& manifest) {
  try {
    nlohmann::json j = nlohmann::json::parse(TextFile::load(manifest.string()).content());
    if (!j.value("complete", true))
      throw Error(manifest.string() +
                  ": complete: false (the synthesis was interrupted); run psp synth again into a "
                  "new folder");
    return j;
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest.string() + ": not valid JSON: " + e.what());
  }
}

// manifest.json, or every manifest-i-of-n.json of a sharded synthesis (all n of them)
std::vector<std::filesystem::path> manifests_of(const std::filesystem::path& root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(root / "manifest.json", ec)) return {root / "manifest.json"};
  std::vector<fs::path> shards;
  int n = 0;
  if (fs::is_directory(root, ec))
    for (const auto& e : fs::directory_iterator(root)) {
      int i = 0, m = 0;
      const std::string name = e.path().filename().string();
      if (std::sscanf(name.c_str(), "manifest-%d-of-%d.json", &i, &m) == 2 && m > 0) {
        shards.push_back(e.path());
        n = std::max(n, m);
      }
    }
  std::sort(shards.begin(), shards.end());
  for (int i = 0; i < n; ++i)
    if (!fs::exists(root / ("manifest-" + std::to_string(i) + "-of-" + std::to_string(n) + ".json"),
                    ec))
      throw Error(root.string() + ": shard manifest-" + std::to_string(i) + "-of-" +
                  std::to_string(n) + ".json is missing (psp synth --shard " + std::to_string(i) +
                  "/" + std::to_string(n) + " not run or not copied here)");
  return shards;
}

bool has_manifest(const std::filesystem::path& root) { return !manifests_of(root).empty(); }

}  // namespace

std::vector<SynthEntry> synth_entries(const std::string& folder, const char* split) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path root = folder;
  std::string want = split;
  if (!has_manifest(root) && has_manifest(root.parent_path()) &&
      (root.filename() == "train" || root.filename() == "val" || root.filename() == "test")) {
    want = root.filename().string();
    root = root.parent_path();
  }
  std::vector<SynthEntry> out;
  const std::vector<fs::path> manifests = manifests_of(root);
  if (manifests.empty()) {
    const fs::path sub = root / split;
    for (std::string& p : npz_files(fs::is_directory(sub, ec) ? sub.string() : folder))
      out.push_back({std::move(p), -1, 0});
    return out;
  }
  for (const fs::path& manifest : manifests) {
    const nlohmann::json j = read_manifest(manifest);
    for (const auto& e : j.value("sequences", nlohmann::json::array())) {
      if (e.value("split", std::string()) != want) continue;
      const fs::path p = root / e.value("npz", std::string());
      if (!fs::exists(p, ec))
        throw Error(manifest.string() + ": lists " + p.string() + ", which is missing");
      out.push_back({p.string(), e.value("frames", -1), e.value("seed", std::uint64_t(0))});
    }
  }
  std::sort(out.begin(), out.end(),
            [](const SynthEntry& a, const SynthEntry& b) { return a.path < b.path; });
  return out;
}

std::vector<std::string> synth_files(const std::string& folder, const char* split) {
  std::vector<std::string> f;
  for (SynthEntry& e : synth_entries(folder, split)) f.push_back(std::move(e.path));
  return f;
}

std::vector<std::string> npz_files(const std::string& dir) {
  std::vector<std::string> f;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return f;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".npz") f.push_back(e.path().string());
  std::sort(f.begin(), f.end());
  return f;
}

}  // namespace psp::synth
