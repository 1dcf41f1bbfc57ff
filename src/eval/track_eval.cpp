#include "eval/track_eval.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"

namespace psp::eval {

std::map<std::string, body::BodySpec> manifest_bodies(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "manifest.json").string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(TextFile::load(path).content());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
  const bool realistic = j.value("/args/mode"_json_pointer, std::string("paper")) == "realistic";
  std::map<std::string, body::BodySpec> out;
  if (!j.contains("sequences"))
    throw Error(path + ": sequences: missing (not a psp synth manifest?)");
  for (const auto& s : j["sequences"]) {
    body::BodySpec b;
    try {
      b.height_m = s.at("height_m").get<double>();
      if (realistic) {
        b.age = s.at("age").get<double>();
        b.sex = s.at("sex").get<std::string>().at(0);
      }
      out[s.at("npz").get<std::string>()] = b;
    } catch (const std::exception& e) {
      throw Error(path + ": sequences: " + e.what());
    }
  }
  return out;
}

RecordingScore score_recording(const body::Motion& m, const io::ImuRecording& rec) {
  RecordingScore r;
  if (!rec.gt_pose.empty()) {
    std::vector<Pose> pred(rec.frames.size());
    for (size_t t = 0; t < pred.size(); ++t)
      std::copy(m.frame(int(t)), m.frame(int(t)) + body::kNumJoints, pred[t].begin());
    r.pose = pose_errors(m.shape, pred, rec.gt_pose, rec.fps);
  }
  if (!rec.gt_trans.empty()) r.translation = translation_errors(m.root_w, rec.gt_trans);
  return r;
}

OracleStages parse_oracle(const std::string& list) {
  OracleStages o;
  std::string word;
  std::istringstream in(list);
  while (std::getline(in, word, ','))
    if (word == "acc")
      o.acc = true;
    else if (word == "pose")
      o.pose = true;
    else if (word == "velocity")
      o.velocity = true;
    else if (word == "contact")
      o.contact = true;
    else if (!word.empty())
      throw Error("--oracle: acc, pose, velocity or contact expected, got '" + word + "'");
  return o;
}

namespace {

// clip c's frame t as the truth a TrackerOracle points to
struct OracleFrame {
  std::array<Vec3, body::kNumJoints> vel_w;
  std::array<double, 2> contact{};
  pipeline::TrackerOracle ptr;
};
const pipeline::TrackerOracle* oracle_frame(const OracleStages& o, const synth::SynthClip& c, int t,
                                            OracleFrame& f) {
  if (!o.any()) return nullptr;
  const auto T = size_t(t);
  f.ptr = {};
  if (o.acc) f.ptr.acc_m = &c.tmpl_imu[T].acc_m;  // what R_a should output
  if (o.pose) f.ptr.R_local = &c.R_local[T];
  if (o.velocity) {
    for (int j = 0; j < body::kNumJoints; ++j)  // root frame -> world by the true root
      f.vel_w[size_t(j)] = c.R_local[T][0] * c.tgt_vel_r[T][size_t(j)];
    f.ptr.vel_w = &f.vel_w;
  }
  if (o.contact) {
    for (int k = 0; k < 2; ++k) f.contact[size_t(k)] = c.foot_contact[T][size_t(k)] > 0.5;
    f.ptr.contact = &f.contact;
  }
  return &f.ptr;
}

}  // namespace

TrackScore score_tracker(const std::string& model_dir, const pipeline::TrackerParams& params,
                         const std::vector<synth::SynthClip>& clips,
                         const std::vector<body::BodySpec>& bodies, const ScoreOptions& opt) {
  const body::Mpfb2Assets* assets = opt.mesh_assets;
  const std::vector<body::BodySpec>* track_bodies = opt.track_bodies;
  if (clips.size() != bodies.size() || (track_bodies && track_bodies->size() != clips.size()))
    throw Error("score_tracker: one body per clip");
  const size_t n = clips.size();
  std::vector<PoseErrors> pose(n);
  std::vector<TranslationErrors> trans(n);
  std::vector<std::vector<Vec3>> roots(opt.keep_roots ? n : 0);
  std::vector<ContactTiming> timing(n);
  std::vector<double> seconds(n, 0.0);
  std::vector<long> nonfinite(n, 0), fallbacks(n, 0);
  std::unique_ptr<Progress> bar;
  if (opt.progress) bar = std::make_unique<Progress>(pipeline::method_name(params.method), long(n));
  const auto nets = pipeline::load_networks(model_dir, params.method);  // once, not per clip
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::exception_ptr failure;
  auto work = [&] {
    pipeline::TrackerOutput out;
    OracleFrame truth;
    for (size_t i; (i = next++) < n;) {
      try {
        const synth::SynthClip& c = clips[i];
        const body::UserBody body = body::make_body(bodies[i]);
        const pipeline::TrackerModel model(
            nets, track_bodies ? body::make_body((*track_bodies)[i]) : body, params);
        pipeline::TrackerState st = pipeline::make_state(model);
        pipeline::tracker_reset(model, st, c.R_local[0].data(),
                                Vec3(c.tgt_trans[0].x(), 0, c.tgt_trans[0].z()));
        std::vector<Pose> pred(static_cast<size_t>(c.frames));
        std::vector<Vec3> root(static_cast<size_t>(c.frames));
        std::vector<std::array<double, 2>> contact(static_cast<size_t>(c.frames));
        const auto t0 = std::chrono::steady_clock::now();
        for (int t = 0; t < c.frames; ++t) {
          pipeline::tracker_step(model, st, c.tgt_imu[size_t(t)], out,
                                 oracle_frame(opt.oracle, c, t, truth));
          pred[size_t(t)] = out.R_local;
          root[size_t(t)] = out.root_w;
          contact[size_t(t)] = out.contact;
        }
        seconds[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::vector<Pose> gt(c.R_local.begin(), c.R_local.end());
        pose[i] = pose_errors(body.shape, pred, gt, c.fps);
        if (assets)
          pose[i].vertex_cm = vertex_error_cm(body::mesh_body(*assets, bodies[i]), pred, gt);
        trans[i] = translation_errors(root, c.tgt_trans);
        if (opt.keep_roots) roots[i] = std::move(root);
        timing[i] = contact_timing(c.foot_contact, contact, c.fps);
        nonfinite[i] = st.est.nonfinite;
        fallbacks[i] = st.physics_fallbacks;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (bar) bar->tick();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::max(1, opt.threads); ++k) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  if (bar) bar->done();
  if (failure) std::rethrow_exception(failure);
  TrackScore sc;
  sc.pose = mean_errors(pose);
  sc.translation = mean_translation(trans);
  sc.contact = pool_contact_timing(timing);
  sc.sequences = long(n);
  sc.per_sequence = pose;
  sc.per_sequence_translation = trans;
  sc.per_sequence_root_w = std::move(roots);
  double sec = 0;
  long frames = 0;
  for (size_t i = 0; i < n; ++i) {
    sec += seconds[i];
    frames += clips[i].frames;
    sc.nonfinite += nonfinite[i];
    sc.physics_fallbacks += fallbacks[i];
  }
  sc.us_per_frame = frames ? sec / double(frames) * 1e6 : 0;
  return sc;
}

}  // namespace psp::eval
