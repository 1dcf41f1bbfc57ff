#include "live/live_loop.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <memory>

#include "core/error.h"
#include "io/bvh.h"
#include "io/imu_recording.h"
#include "live/osc.h"
#include "live/udp.h"
#include "live/vmc.h"
#include "live/websocket.h"
#include "pipeline/offline.h"

namespace psp::live {

long resident_kb() {
  long pages = 0, rss = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &rss) != 2) rss = 0;
    std::fclose(f);
  }
  return rss * (sysconf(_SC_PAGESIZE) / 1024);
}

bool LiveParams::validate(std::string* error) const {
  if (!assembler.validate(error) || !calibration.validate(error)) return false;
  if (ws_port < -1 || ws_port > 65535 || max_frames < 0 || idle_stop_s < 0) {
    if (error) *error = "ws_port -1..65535, max_frames >= 0, idle_stop_s >= 0";
    return false;
  }
  return true;
}

namespace {

// The session recording: output motion, the tracker's input, the raw stream (when raw).
struct Recorder {
  body::Motion motion;
  std::vector<float> times;
  std::vector<std::uint8_t> flags;
  io::ImuRecording input;
  std::vector<pipeline::RawImuFrame> raw;  // as read (acceleration kinds mixed), converted at the end
  void reserve(long frames) {
    motion.R_local.reserve(size_t(frames) * body::kNumJoints);
    motion.root_w.reserve(size_t(frames));
    times.reserve(size_t(frames)), flags.reserve(size_t(frames) * nn::kImus);
    input.frames.reserve(size_t(frames)), raw.reserve(size_t(frames));
  }
};

struct LatencyRing {
  std::vector<float> us = std::vector<float>(1 << 16);
  long n = 0;
  void add(double v) { us[size_t(n++ % long(us.size()))] = float(v); }
  std::pair<double, double> percentiles() const {
    std::vector<float> v(us.begin(), us.begin() + std::min<long>(n, long(us.size())));
    if (v.empty()) return {0, 0};
    std::sort(v.begin(), v.end());
    return {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 99 / 100)]};
  }
};

// the viewer's per-frame JSON into a fixed buffer (no allocation)
std::size_t frame_json(char* buf, std::size_t cap, const AssembledFrame& f, const pipeline::TrackerOutput& o) {
  int n = std::snprintf(buf, cap, "{\"type\":\"frame\",\"i\":%ld,\"t\":%.4f,\"root\":[%.4f,%.4f,%.4f],\"contact\":[%.3f,%.3f],\"flags\":[",
                        f.index, f.t_s, o.root_w.x(), o.root_w.y(), o.root_w.z(), o.contact[0], o.contact[1]);
  for (int i = 0; i < nn::kImus; ++i) n += std::snprintf(buf + n, cap - size_t(n), i ? ",%d" : "%d", f.flag[size_t(i)]);
  n += std::snprintf(buf + n, cap - size_t(n), "],\"q\":[");
  for (int j = 0; j < body::kNumJoints; ++j) {
    const Quat q(o.R_local[size_t(j)]);
    n += std::snprintf(buf + n, cap - size_t(n), "%s%.5f,%.5f,%.5f,%.5f", j ? "," : "", q.w(), q.x(), q.y(), q.z());
  }
  n += std::snprintf(buf + n, cap - size_t(n), "]}");
  return size_t(n);
}

std::string skeleton_json(const pipeline::TrackerBody& b) {
  std::string s = fmt::format("{{\"type\":\"skeleton\",\"fps\":60,\"height\":{:.4f},\"parents\":[", b.shape.height);
  for (int j = 0; j < body::kNumJoints; ++j) s += fmt::format("{}{}", j ? "," : "", body::kParents[size_t(j)]);
  s += "],\"offsets\":[";
  for (int j = 0; j < body::kNumJoints; ++j) {
    const Vec3& o = b.shape.offsets[size_t(j)];
    s += fmt::format("{}[{:.4f},{:.4f},{:.4f}]", j ? "," : "", o.x(), o.y(), o.z());
  }
  return s + "],\"sites\":[\"left_forearm\",\"right_forearm\",\"left_lower_leg\",\"right_lower_leg\",\"head\",\"pelvis\"]}";
}

void status_line(const LiveSummary& s, double fps, const LatencyRing& lat, const char* phase) {
  const long k = std::min<long>(lat.n, 120);
  std::array<float, 120> last{};
  for (long i = 0; i < k; ++i) last[size_t(i)] = lat.us[size_t((lat.n - 1 - i) % long(lat.us.size()))];
  std::sort(last.begin(), last.begin() + k);
  std::fprintf(stderr, "\rpsp live: %s %5.1f fps | latency %.2f ms (p99 %.2f) | held", phase, fps,
               k ? last[size_t(k / 2)] / 1000 : 0.0, k ? last[size_t(std::min<long>(k - 1, k * 99 / 100))] / 1000 : 0.0);
  for (const auto& st : s.site) std::fprintf(stderr, " %ld", st.held);
  std::fprintf(stderr, " | lost");
  for (const auto& st : s.site) std::fprintf(stderr, " %ld", st.lost);
  std::fprintf(stderr, " | bad %ld | %ld MB  ", s.malformed, resident_kb() / 1024);
}

}  // namespace

LiveSummary run_live(const pipeline::TrackerModel& model, SensorSource& src, const SensorMap& map,
                     std::optional<pipeline::Calibration> cal, const LiveParams& p, LiveControl& ctl,
                     const std::string& calibration_out) {
  std::string err;
  if (!p.validate(&err)) throw Error("live: " + err);
  // outputs (set-up errors are boundary errors: thrown before anything runs)
  std::unique_ptr<UdpSocket> vmc_socket;
  Endpoint vmc_to;
  if (!p.vmc.empty()) vmc_to = parse_endpoint(p.vmc, "--vmc"), vmc_socket = std::make_unique<UdpSocket>();
  std::unique_ptr<WebSocketServer> ws;
  if (p.ws_port >= 0) {
    ws = std::make_unique<WebSocketServer>(p.ws_port);
    ws->set_greeting(skeleton_json(model.body()));
    ctl.ws_port = ws->port();
  }
  const bool recording = !p.record_prefix.empty();
  Recorder rec;
  if (recording) rec.reserve(long(p.assembler.fps * 600));  // 10 minutes before the first regrowth

  AssemblerState as;
  assembler_bind(as, map, src);
  int bound_devices = src.device_count();
  LiveCalibrationState lcs = make_live_calibration(p.calibration);
  pipeline::TrackerState ts = pipeline::make_state(model);
  pipeline::tracker_reset(model, ts);
  pipeline::TrackerOutput out;
  std::vector<SensorSample> samples;
  samples.reserve(1 << 14);
  std::vector<std::uint8_t> osc_buf(8192), json_buf(1 << 15);
  OscWriter osc(osc_buf.data(), osc_buf.size());
  AssembledFrame frame;
  LatencyRing lat;
  LiveSummary s;
  double last_data = steady_seconds(), last_status = last_data, status_frames_t = last_data;
  long status_frames = 0;
  bool prompted = false;
  bool rss_taken = false;

  auto track = [&](const nn::ImuFrame& in) {
    pipeline::tracker_step(model, ts, in, out);
    bool finite = out.root_w.allFinite();
    for (const Mat3& R : out.R_local) finite &= R.allFinite();
    s.nonfinite_out += !finite;
    if (vmc_socket) {
      bool tracking = true;
      for (auto fl : frame.flag) tracking &= fl != kLost;
      bool sent = true;
      for (int part = 0; part < kVmcBundles; ++part) {
        encode_vmc(model.body().shape, VmcFrame{frame.t_s, &out.R_local, out.root_w, tracking}, part, osc);
        sent &= !osc.overflow() && vmc_socket->send(osc.data(), osc.size(), vmc_to);
      }
      s.vmc_sent += sent;
    }
    if (ws && ws->clients() > 0) {
      const std::size_t n = frame_json(reinterpret_cast<char*>(json_buf.data()), json_buf.size(), frame, out);
      ws->broadcast(reinterpret_cast<const char*>(json_buf.data()), n);
    }
    lat.add((steady_seconds() - frame.trigger_arrival_s) * 1e6);
    if (recording) {
      rec.motion.R_local.insert(rec.motion.R_local.end(), out.R_local.begin(), out.R_local.end());
      rec.motion.root_w.push_back(out.root_w);
      rec.times.push_back(float(frame.t_s));
      rec.flags.insert(rec.flags.end(), frame.flag.begin(), frame.flag.end());
      rec.input.frames.push_back(in);
    }
    ++s.frames;
    ctl.frames = s.frames;
  };

  auto process = [&](const AssembledFrame& frame) {
    if (frame.calibrated) {
      nn::ImuFrame in;
      in.R_mb = frame.raw.R_is, in.acc_m = frame.raw.acc_s, in.gyro_m = frame.raw.gyro_s;
      track(in);
      return;
    }
    if (recording) rec.raw.push_back(frame.raw);
    if (!cal) {  // calibrate live first
      ++s.calibration_frames;
      if (!prompted) std::fprintf(stderr, "%s\n", lcs.last_message.c_str()), prompted = true;
      if (live_calibration_feed(p.calibration, lcs, frame.raw)) {
        std::fprintf(stderr, "%s\n", lcs.last_message.c_str());
        if (lcs.phase == LiveCalibrationState::done) {
          cal = lcs.result;
          if (!calibration_out.empty()) pipeline::save_calibration(calibration_out, *cal), std::fprintf(stderr, "wrote %s\n", calibration_out.c_str());
          pipeline::tracker_reset(model, ts);  // the user stands in the calibration pose
        }
      }
      return;
    }
    if (ctl.heading_reset.exchange(false)) {
      const double deg = pipeline::heading_reset(*cal, frame.raw, p.calibration.calib.npose);
      ++s.heading_resets;
      std::fprintf(stderr, "\nheading reset: largest correction %.1f deg\n", deg);
    }
    nn::ImuFrame in = pipeline::apply_calibration(*cal, frame.raw);
    track(in);
  };

  while (!ctl.stop) {
    samples.clear();
    const bool alive = src.poll(0.005, samples);
    if (src.device_count() != bound_devices) assembler_bind(as, map, src), bound_devices = src.device_count();
    const double now = steady_seconds();
    if (!samples.empty()) last_data = now;
    // frames are taken out after every sample: a backlog (the tracker or the sender stalled) must
    // not overrun the assembler's rings
    for (const SensorSample& x : samples) {
      assembler_push(p.assembler, as, x);
      // bounded even if the assembler misbehaved: no sample may stall the loop (and Ctrl-C)
      for (int k = 0; k < 4 * AssemblerState::kRing && assembler_next(p.assembler, as, frame); ++k) process(frame);
    }
    if (ws) ws->service();
    if (!rss_taken && s.frames >= 600) s.rss_kb_start = resident_kb(), rss_taken = true;  // warmed up
    if (p.status_period_s > 0 && now - last_status >= p.status_period_s) {
      for (int i = 0; i < nn::kImus; ++i) s.site[size_t(i)] = as.site[size_t(i)].stats;
      s.malformed = src.stats().malformed;
      const double fps = double(s.frames + s.calibration_frames - status_frames) / (now - status_frames_t);
      status_line(s, fps, lat, cal || frame.calibrated ? "tracking" : "calibrating");
      last_status = status_frames_t = now;
      status_frames = s.frames + s.calibration_frames;
    }
    if (!alive || (p.max_frames > 0 && s.frames >= p.max_frames) || (p.idle_stop_s > 0 && now - last_data > p.idle_stop_s)) break;
  }
  if (p.status_period_s > 0) std::fprintf(stderr, "\n");

  for (int i = 0; i < nn::kImus; ++i) {
    s.site[size_t(i)] = as.site[size_t(i)].stats;
    s.held += s.site[size_t(i)].held, s.lost += s.site[size_t(i)].lost, s.nonfinite_in += s.site[size_t(i)].nonfinite;
  }
  s.late = as.late, s.unmapped = as.unmapped;
  s.malformed = src.stats().malformed, s.datagrams = src.stats().datagrams, s.samples = src.stats().samples;
  s.physics_fallbacks = ts.physics_fallbacks;
  s.calibration_retries = lcs.retries;
  s.ws_dropped = ws ? ws->dropped_frames() : 0;
  std::tie(s.median_us, s.p99_us) = lat.percentiles();
  s.rss_kb_end = resident_kb();
  s.calibration = cal;

  if (recording && s.frames > 0) {  // the session, whatever stopped it
    rec.motion.fps = p.assembler.fps;
    rec.motion.shape = model.body().shape;
    io::BvhWriteParams bw;
    bw.unit = p.bvh_unit;
    io::write_bvh_file(p.record_prefix + ".bvh", rec.motion, bw);
    pipeline::BodySpec spec = p.wearer;  // the real wearer (was always written as a male of unknown age)
    spec.height_m = model.body().shape.height;
    const std::int64_t n = s.frames;
    pipeline::write_smpl_npz(p.record_prefix + ".npz", rec.motion, model.body(), spec,
                             {io::npy_f32("time", rec.times, {n}), io::npy_u8("site_flags", rec.flags, {n, nn::kImus})});
    rec.input.fps = p.assembler.fps;
    rec.input.height_m = model.body().shape.height;
    rec.input.age = spec.age, rec.input.sex = spec.sex;
    io::write_imu_recording_npz(p.record_prefix + "_sensors.npz", rec.input);
    std::fprintf(stderr, "wrote %s.bvh, %s.npz, %s_sensors.npz", p.record_prefix.c_str(), p.record_prefix.c_str(), p.record_prefix.c_str());
    if (cal && !rec.raw.empty()) {  // raw sensors as read (calibration phase included), for psp calibrate / track
      io::ImuRecording raw;
      raw.fps = p.assembler.fps;
      raw.calibrated = false;
      raw.height_m = model.body().shape.height;
      raw.age = spec.age, raw.sex = spec.sex;
      raw.frames.reserve(rec.raw.size());
      for (const auto& f : rec.raw) {  // mixed acceleration kinds -> what an accelerometer reads (specific force in S)
        const pipeline::RawImuFrame r = pipeline::raw_from_calibrated(*cal, pipeline::apply_calibration(*cal, f));
        raw.frames.push_back(nn::ImuFrame{r.R_is, r.acc_s, r.gyro_s});
      }
      io::write_imu_recording_npz(p.record_prefix + "_raw.npz", raw);
      pipeline::save_calibration(p.record_prefix + "_calibration.json", *cal);
      std::fprintf(stderr, ", %s_raw.npz, %s_calibration.json", p.record_prefix.c_str(), p.record_prefix.c_str());
    }
    std::fprintf(stderr, "\n");
  }
  return s;
}

}  // namespace psp::live
