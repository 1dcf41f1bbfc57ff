// psp scan: load and convert every motion file of the shared mocap data; per-dataset counts,
// minutes, retargeting fidelity and floor contact; a markdown table on stdout, JSON on request.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <thread>

#include "apps/psp/motion_options.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "io/data_dir.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct ScanArgs {
  std::string data, json, only;
  int threads = 2;
  int limit = 0;
};

struct ClipResult {
  std::string file, group, error;
  int frames = 0;  // at 60 Hz
  double minutes = 0, mean_err = 0, max_err = 0, raw_err = 0, lowest = 0, below = 0,
         floor_offset = 0;
};

struct Job {
  std::string path, dataset, group;
  bool tpose_first = false;
};

// --only "a,b": the archive name contains one of the comma-separated words
bool selected(const std::string& name, const std::string& only) {
  if (only.empty()) return true;
  size_t start = 0;
  while (start <= only.size()) {
    size_t comma = only.find(',', start);
    if (comma == std::string::npos) comma = only.size();
    const std::string word = only.substr(start, comma - start);
    if (!word.empty() && name.find(word) != std::string::npos) return true;
    start = comma + 1;
  }
  return false;
}

std::vector<Job> collect_jobs(const std::string& data, const ScanArgs& a) {
  std::vector<Job> jobs;
  const fs::path mocap = fs::path(data) / "mocap";
  std::vector<fs::path> archives;
  for (const auto& e : fs::directory_iterator(mocap))
    if (e.path().string().size() > 7 &&
        e.path().string().rfind(".tar.xz") == e.path().string().size() - 7)
      archives.push_back(e.path());
  std::sort(archives.begin(), archives.end());
  for (const auto& ar : archives) {
    std::string name = ar.filename().string();
    name = name.substr(0, name.size() - 7);
    if (!selected(name, a.only)) continue;
    std::fprintf(stderr, "scan: unpacking %s (once, into the cache)\n", ar.filename().c_str());
    const std::string dir = io::unpack_archive(ar.string());
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      const std::string ext = to_lower(e.path().extension().string());
      if (ext == ".bvh" || ext == ".amc") files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    int n = 0;
    for (const auto& f : files) {
      if (a.limit > 0 && n++ >= a.limit) break;
      Job j{f, name, name, false};
      if (name.find("cmu") != std::string::npos) {
        j.tpose_first = true;  // iClone conversions prepend a T-pose frame (SOURCE-README)
        j.group = name + "/subject-" + fs::path(f).parent_path().filename().string();
      }
      jobs.push_back(j);
    }
  }
  return jobs;
}

ClipResult run_job(const Job& job) {
  ClipResult r;
  r.file = job.path;
  r.group = job.group;
  try {
    MotionOptions o;
    o.tpose_first = job.tpose_first;
    retarget::RetargetReport rep;
    const body::Motion m = load_with_options(job.path, o, &rep);
    r.frames = m.n_frames();
    r.minutes = m.duration() / 60.0;
    r.mean_err = rep.mean_bone_error_deg;
    r.max_err = rep.max_bone_error_deg;
    r.raw_err = rep.raw_mean_bone_error_deg;
    r.lowest = rep.lowest_foot_m;
    r.below = rep.frames_below_1cm;
    r.floor_offset = rep.floor_offset;
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

struct Summary {
  int files = 0, ok = 0, within_2cm = 0;
  double minutes = 0, err_sum = 0, raw_sum = 0, err_max = 0, lowest_min = 1e9, lowest_max = -1e9,
         floor_abs_max = 0;
  int floor_within_2cm = 0;
  long frames = 0;
  std::vector<std::string> failures;
  void add(const ClipResult& r) {
    ++files;
    if (!r.error.empty()) {
      failures.push_back(r.file + ": " + r.error);
      return;
    }
    ++ok;
    minutes += r.minutes;
    frames += r.frames;
    err_sum += r.mean_err * r.frames;
    raw_sum += r.raw_err * r.frames;
    err_max = std::max(err_max, r.max_err);
    lowest_min = std::min(lowest_min, r.lowest);
    lowest_max = std::max(lowest_max, r.lowest);
    within_2cm += std::abs(r.lowest) <= 0.02;
    floor_abs_max = std::max(floor_abs_max, std::abs(r.floor_offset));
    floor_within_2cm += std::abs(r.floor_offset) <= 0.02;
  }
  nlohmann::json json() const {
    return {{"files", files},
            {"converted", ok},
            {"minutes", minutes},
            {"frames_60hz", frames},
            {"bone_error_mean_deg", frames ? err_sum / double(frames) : 0.0},
            {"bone_error_max_deg", err_max},
            {"bone_error_raw_mean_deg", frames ? raw_sum / double(frames) : 0.0},
            {"lowest_foot_min_m", ok ? lowest_min : 0.0},
            {"lowest_foot_max_m", ok ? lowest_max : 0.0},
            {"clips_lowest_foot_within_2cm", within_2cm},
            {"floor_fit_abs_max_m", floor_abs_max},
            {"clips_floor_fit_within_2cm", floor_within_2cm},
            {"failures", failures}};
  }
};

void print_table(const std::map<std::string, Summary>& by) {
  std::printf(
      "| dataset / group | files | converted | minutes | bone dir. mean (deg) | max (deg) | raw "
      "mean (deg) | "
      "lowest foot min..max (cm) | clips within 2 cm | floor fit max (cm) | clips fit within 2 cm "
      "|\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [name, s] : by)
    std::printf(
        "| %s | %d | %d | %.1f | %.3f | %.2f | %.2f | %.2f..%.2f | %d/%d | %.2f | %d/%d |\n",
        name.c_str(), s.files, s.ok, s.minutes, s.frames ? s.err_sum / double(s.frames) : 0.0,
        s.err_max, s.frames ? s.raw_sum / double(s.frames) : 0.0, s.ok ? 100 * s.lowest_min : 0.0,
        s.ok ? 100 * s.lowest_max : 0.0, s.within_2cm, s.ok, 100 * s.floor_abs_max,
        s.floor_within_2cm, s.ok);
}

void run_scan(const ScanArgs& a) {
  const std::string data = io::resolve_data_dir(a.data);
  const std::vector<Job> jobs = collect_jobs(data, a);
  std::vector<ClipResult> results(jobs.size());
  std::atomic<size_t> next{0};
  std::mutex mu;
  Progress bar("scan", long(jobs.size()));
  auto worker = [&] {
    for (size_t i; (i = next++) < jobs.size();) {
      results[i] = run_job(jobs[i]);
      std::lock_guard<std::mutex> lock(mu);
      bar.tick(1, fs::path(jobs[i].path).filename().string());
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, a.threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  bar.done();

  std::map<std::string, Summary> by;
  for (size_t i = 0; i < jobs.size(); ++i) {
    by[jobs[i].dataset].add(results[i]);
    if (jobs[i].group != jobs[i].dataset) by[jobs[i].group].add(results[i]);
  }
  print_table(by);
  for (const auto& [name, s] : by)
    for (const auto& f : s.failures) std::printf("FAILED %s\n", f.c_str());
  if (!a.json.empty()) {
    nlohmann::json j;
    for (const auto& [name, s] : by) j["datasets"][name] = s.json();
    for (const auto& r : results)
      j["clips"].push_back({{"file", fs::relative(r.file, io::cache_dir()).string()},
                            {"frames", r.frames},
                            {"bone_error_mean_deg", r.mean_err},
                            {"bone_error_max_deg", r.max_err},
                            {"bone_error_raw_mean_deg", r.raw_err},
                            {"lowest_foot_m", r.lowest},
                            {"frames_below_1cm", r.below},
                            {"floor_fit_m", r.floor_offset},
                            {"error", r.error}});
    write_text_file(a.json, j.dump(1) + "\n");
  }
}

}  // namespace

void add_scan(CLI::App& app) {
  auto a = std::make_shared<ScanArgs>();
  CLI::App* cmd = app.add_subcommand(
      "scan", "load and convert every motion file in the data folder; report per dataset");
  cmd->add_option("--data", a->data, "data folder (default $PSP_DATA_DIR or ../shared/data)");
  cmd->add_option("--json", a->json, "write per-dataset and per-clip results (JSON)");
  cmd->add_option("--only", a->only, "only archives whose name contains this text");
  cmd->add_option("--limit", a->limit, "at most this many files per archive (0 = all)");
  cmd->add_option("--threads", a->threads, "worker threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->callback([a] { run_scan(*a); });
}

}  // namespace psp::apps
