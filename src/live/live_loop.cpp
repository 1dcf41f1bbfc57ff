#include "live/live_loop.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/field_check.h"
#include "core/percentile.h"
#include "io/bvh.h"
#include "io/imu_recording.h"
#include "io/smpl_npz.h"
#include "live/osc.h"
#include "live/vmc.h"
#include "live/websocket.h"
#include "net/udp.h"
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
  return FieldCheck(error)
      .need(ws_port >= -1 && ws_port <= 65535, "ws_port", ws_port, "-1 (off) .. 65535")
      .need(max_frames >= 0, "max_frames", double(max_frames), ">= 0")
      .need(idle_stop_s >= 0, "idle_stop_s", idle_stop_s, ">= 0 s")
      .ok();
}

namespace {

// The session recording: output motion, the tracker's input, the raw stream (when raw).
struct Recorder {
  body::Motion motion;
  std::vector<float> times;
  std::vector<std::uint8_t> flags;
  io::ImuRecording input;
  std::vector<RawImuFrame> raw;  // as read (acceleration kinds mixed), converted at the end
  void reserve(long frames) {
    motion.R_local.reserve(size_t(frames) * body::kNumJoints);
    motion.root_w.reserve(size_t(frames));
    times.reserve(size_t(frames)), flags.reserve(size_t(frames) * kImus);
    input.frames.reserve(size_t(frames)), raw.reserve(size_t(frames));
  }
};

// The session journal (issue 16: a killed session lost its --record): every tracked frame is
// appended to PREFIX.journal as one fixed-size record through a buffer sized at start (no
// allocation per frame), flushed about once a second; a session that ends writes its files and
// removes it; after a kill `psp recover PREFIX` writes the files from it.
constexpr const char* kJournalMagic = "PSP-LIVE-JOURNAL 1";
struct JournalRecord {
  double t_s;
  float root_w[3];
  float q_local[body::kNumJoints][4];  // (w, x, y, z)
  std::uint8_t flags[kImus];
  std::uint8_t pad[2];
  float input[kImus][10];  // R_MB as (w, x, y, z), acc_m, gyro_m
};
static_assert(sizeof(JournalRecord) == 656, "the journal's record layout is a file format");

JournalRecord journal_record(double t, const pipeline::TrackerOutput& o,
                             const std::array<std::uint8_t, kImus>& flags, const ImuFrame& in) {
  JournalRecord r{};
  r.t_s = t;
  for (int k = 0; k < 3; ++k) r.root_w[k] = float(o.root_w[k]);
  for (int j = 0; j < body::kNumJoints; ++j) {
    const Quat q(o.R_local[size_t(j)]);
    r.q_local[j][0] = float(q.w()), r.q_local[j][1] = float(q.x());
    r.q_local[j][2] = float(q.y()), r.q_local[j][3] = float(q.z());
  }
  for (int i = 0; i < kImus; ++i) {
    r.flags[i] = flags[size_t(i)];
    const Quat q(in.R_mb[size_t(i)]);
    const float v[10] = {float(q.w()),
                         float(q.x()),
                         float(q.y()),
                         float(q.z()),
                         float(in.acc_m[size_t(i)].x()),
                         float(in.acc_m[size_t(i)].y()),
                         float(in.acc_m[size_t(i)].z()),
                         float(in.gyro_m[size_t(i)].x()),
                         float(in.gyro_m[size_t(i)].y()),
                         float(in.gyro_m[size_t(i)].z())};
    std::copy(v, v + 10, r.input[i]);
  }
  return r;
}

struct LatencyRing {
  std::vector<float> us = std::vector<float>(1 << 16);
  long n = 0;
  void add(double v) { us[size_t(n++ % long(us.size()))] = float(v); }
  std::pair<double, double> percentiles() const {
    std::vector<float> v(us.begin(), us.begin() + std::min<long>(n, long(us.size())));
    return median_p99(v.begin(), v.end());
  }
};

// the viewer's per-frame JSON into a fixed buffer (no allocation)
std::size_t frame_json(char* buf, std::size_t cap, const AssembledFrame& f,
                       const pipeline::TrackerOutput& o) {
  int n = std::snprintf(buf, cap,
                        "{\"type\":\"frame\",\"i\":%ld,\"t\":%.4f,\"root\":[%.4f,%.4f,%.4f],"
                        "\"contact\":[%.3f,%.3f],\"flags\":[",
                        f.index, f.t_s, o.root_w.x(), o.root_w.y(), o.root_w.z(), o.contact[0],
                        o.contact[1]);
  for (int i = 0; i < kImus; ++i)
    n += std::snprintf(buf + n, cap - size_t(n), i ? ",%d" : "%d", f.flag[size_t(i)]);
  n += std::snprintf(buf + n, cap - size_t(n), "],\"q\":[");
  for (int j = 0; j < body::kNumJoints; ++j) {
    const Quat q(o.R_local[size_t(j)]);
    n += std::snprintf(buf + n, cap - size_t(n), "%s%.5f,%.5f,%.5f,%.5f", j ? "," : "", q.w(),
                       q.x(), q.y(), q.z());
  }
  n += std::snprintf(buf + n, cap - size_t(n), "]}");
  return size_t(n);
}

std::string skeleton_json(const body::UserBody& b) {
  std::string s = fmt::format("{{\"type\":\"skeleton\",\"fps\":60,\"height\":{:.4f},\"parents\":[",
                              b.shape.height);
  for (int j = 0; j < body::kNumJoints; ++j)
    s += fmt::format("{}{}", j ? "," : "", body::kParents[size_t(j)]);
  s += "],\"offsets\":[";
  for (int j = 0; j < body::kNumJoints; ++j) {
    const Vec3& o = b.shape.offsets[size_t(j)];
    s += fmt::format("{}[{:.4f},{:.4f},{:.4f}]", j ? "," : "", o.x(), o.y(), o.z());
  }
  s += "],\"sites\":[";
  for (int i = 0; i < kImus; ++i) s += fmt::format("{}\"{}\"", i ? "," : "", kImuNames[size_t(i)]);
  return s + "]}";
}

void status_line(const LiveSummary& s, double fps, const LatencyRing& lat, const char* phase,
                 const char* body) {
  const long k = std::min<long>(lat.n, 120);
  std::array<float, 120> last{};
  for (long i = 0; i < k; ++i)
    last[size_t(i)] = lat.us[size_t((lat.n - 1 - i) % long(lat.us.size()))];
  const auto [p50, p99] = median_p99(last.begin(), last.begin() + k);
  std::fprintf(stderr, "\rpsp live: %s %5.1f fps | latency %.2f ms (p99 %.2f) | held", phase, fps,
               p50 / 1000, p99 / 1000);
  for (const auto& st : s.site) std::fprintf(stderr, " %ld", st.held);
  std::fprintf(stderr, " | lost");
  for (const auto& st : s.site) std::fprintf(stderr, " %ld", st.lost);
  std::fprintf(stderr, " | bad %ld | %ld MB%s  ", s.malformed, resident_kb() / 1024, body);
}

}  // namespace

namespace {

// A body to switch to, made off the real-time thread (the physics model and its state allocate)
struct Handover {
  std::unique_ptr<pipeline::TrackerModel> model;
  pipeline::TrackerState state;
};

// One live session: the constant inputs, the outputs opened at start, and every per-stream state.
// run_live's stages below are functions on it.
struct Session {
  Session(const pipeline::TrackerModel& m, SensorSource& source, const SensorMap& sensor_map,
          const LiveParams& params, LiveControl& control, const std::string& cal_out,
          std::optional<pipeline::Calibration> calibration)
      : model(&m),
        src(source),
        map(sensor_map),
        p(params),
        ctl(control),
        calibration_out(cal_out),
        cal(std::move(calibration)),
        lcs(make_live_calibration(params.calibration)),
        ts(pipeline::make_state(m)) {}
  const pipeline::TrackerModel* model;  // the body tracked: the caller's, or the one switched to
  SensorSource& src;
  const SensorMap& map;
  const LiveParams& p;
  LiveControl& ctl;
  const std::string& calibration_out;
  std::optional<pipeline::Calibration> cal;
  // outputs (set-up errors are boundary errors: thrown before anything runs)
  std::unique_ptr<net::UdpSocket> vmc_socket;
  net::Endpoint vmc_to;
  std::unique_ptr<WebSocketServer> ws;
  bool recording = false;
  Recorder rec;
  // per-stream state
  AssemblerState as;
  int bound_devices = 0;
  LiveCalibrationState lcs;
  pipeline::TrackerState ts;
  bool start_pending = true;  // reset the tracker to the start pose at the next tracked frame
  pipeline::TrackerOutput out;
  std::vector<SensorSample> samples;
  std::vector<std::uint8_t> osc_buf = std::vector<std::uint8_t>(8192),
                            json_buf = std::vector<std::uint8_t>(1 << 15);
  OscWriter osc{osc_buf.data(), osc_buf.size()};
  AssembledFrame frame;
  LatencyRing lat;
  LiveSummary s;
  double last_data = 0, last_status = 0, status_frames_t = 0;
  long status_frames = 0;
  bool prompted = false, rss_taken = false;
  std::FILE* journal = nullptr;
  std::vector<char> journal_buf;
  // --height auto (LiveParams::shape): the estimate, and the body it switches to once confident
  std::optional<pipeline::ShapeState> shape;
  pipeline::ShapeEstimate shape_est;
  std::future<Handover> pending;
  std::unique_ptr<pipeline::TrackerModel> switched;
  ~Session() {
    if (journal) std::fclose(journal);
  }
};

void open_journal(Session& x) {
  const std::string path = x.p.record_prefix + ".journal";
  x.journal = std::fopen(path.c_str(), "wb");
  if (!x.journal) throw Error(path + ": cannot write the session journal");
  x.journal_buf.resize(1 << 20);
  std::setvbuf(x.journal, x.journal_buf.data(), _IOFBF, x.journal_buf.size());
  body::BodySpec spec = x.p.wearer;
  spec.height_m = x.model->body().shape.height;
  const nlohmann::json h = {
      {"fps", x.p.assembler.fps},
      {"bvh_unit", int(x.p.bvh_unit)},
      {"wearer",
       {{"height_m", spec.height_m}, {"age", spec.age}, {"sex", std::string(1, spec.sex)}}},
      {"body",
       body::body_file_json(x.model->body().shape, x.model->body().segments, "live session", {})}};
  const std::string head = std::string(kJournalMagic) + "\n" + h.dump() + "\n";
  std::fwrite(head.data(), 1, head.size(), x.journal);
  std::fflush(x.journal);
}

// Start: outputs, the recorder, the assembler bound to the source, calibration and tracker states
void open_session(Session& x) {
  if (!x.p.vmc.empty())
    x.vmc_to = net::parse_endpoint(x.p.vmc, "--vmc"),
    x.vmc_socket = std::make_unique<net::UdpSocket>();
  if (x.p.ws_port >= 0) {
    x.ws = std::make_unique<WebSocketServer>(x.p.ws_port);
    x.ws->set_greeting(skeleton_json(x.model->body()));
    x.ctl.ws_port = x.ws->port();
  }
  x.recording = !x.p.record_prefix.empty();
  if (x.recording) x.rec.reserve(long(x.p.assembler.fps * 600));  // 10 min before a regrowth
  if (x.recording) open_journal(x);
  assembler_bind(x.as, x.map, x.src);
  x.bound_devices = x.src.device_count();
  pipeline::tracker_reset(*x.model, x.ts);
  if (x.p.shape) x.shape = pipeline::make_shape_state(*x.p.shape);
  x.samples.reserve(1 << 14);
  x.last_data = x.last_status = x.status_frames_t = steady_seconds();
}

// Outputs of one tracked frame: VMC to the avatar app, JSON to the browser viewers
void send_outputs(Session& x) {
  if (x.vmc_socket) {
    bool tracking = true;
    for (auto fl : x.frame.flag) tracking &= fl != kLost;
    bool sent = true;
    for (int part = 0; part < kVmcBundles; ++part) {
      encode_vmc(x.model->body().shape,
                 VmcFrame{x.frame.t_s, &x.out.R_local, x.out.root_w, tracking}, part, x.osc);
      sent &= !x.osc.overflow() && x.vmc_socket->send(x.osc.data(), x.osc.size(), x.vmc_to);
    }
    x.s.vmc_sent += sent;
  }
  if (x.ws && x.ws->clients() > 0) {
    const std::size_t n =
        frame_json(reinterpret_cast<char*>(x.json_buf.data()), x.json_buf.size(), x.frame, x.out);
    x.ws->broadcast(reinterpret_cast<const char*>(x.json_buf.data()), n);
  }
}

// Tracking one calibrated frame (the tracker, paper Fig. 1), its outputs and its recording
// the start pose (LiveParams::start): automatic = the calibration pose after a live calibration,
// else standing as the first frame shows it
void start_stream(Session& x, const ImuFrame& first) {
  pipeline::StartPose s = x.p.start;
  if (s == pipeline::StartPose::automatic || s == pipeline::StartPose::ground_truth)
    s = x.s.calibration_frames > 0 ? (x.p.calibration.calib.npose ? pipeline::StartPose::npose
                                                                  : pipeline::StartPose::tpose)
                                   : pipeline::StartPose::standing;
  const pipeline::LocalPose R = pipeline::start_pose(s, first);
  pipeline::tracker_reset(*x.model, x.ts, R.data());
  x.start_pending = false;
}

// --height auto: the stature from the motion so far (once a second); once it is confident, the
// body is made on another thread and the tracker goes on with it between two frames
// (tracker_handover: pose and position continue)
void start_switch(Session& x) {
  x.pending =
      std::async(std::launch::async, [nets = x.model->networks(), params = x.model->params(),
                                      sex = x.p.wearer.sex, h = x.shape_est.height_m] {
        body::BodySpec spec;
        spec.height_m = h;
        spec.sex = sex;
        auto model = std::make_unique<pipeline::TrackerModel>(nets, body::make_body(spec), params);
        pipeline::TrackerState state = pipeline::make_state(*model);
        return Handover{std::move(model), std::move(state)};
      });
}

void finish_switch(Session& x) {
  try {
    Handover h = x.pending.get();
    pipeline::tracker_handover(*h.model, x.ts, h.state, x.out);
    h.state.opt.reset();  // the previous body's physics state, before its model goes
    x.switched = std::move(h.model);
    x.model = x.switched.get();
    const double now_s = double(x.s.frames) / x.p.assembler.fps;
    if (x.s.body_switch_s < 0) x.s.body_switch_s = now_s;
    ++x.s.body_switches;
    if (x.ws) {
      const std::string skeleton = skeleton_json(x.model->body());
      x.ws->set_greeting(skeleton);
      x.ws->broadcast(skeleton.data(), skeleton.size());
    }
    std::fprintf(stderr,
                 "\npsp live: %.0f s: now on the body the sensors show: %s (%.1f +- %.1f cm)\n",
                 now_s, x.model->body().describe.c_str(), x.shape_est.height_m * 100,
                 x.shape_est.sigma_m * 100);
  } catch (const std::exception& e) {  // the body stays; tracking goes on
    x.shape.reset();
    std::fprintf(stderr, "\npsp live: the estimated body could not be made (%s); staying on %s\n",
                 e.what(), x.model->body().describe.c_str());
  }
}

void follow_shape(Session& x, const ImuFrame& in) {
  if (!x.shape) return;
  pipeline::shape_step(*x.p.shape, *x.shape, in);
  if (x.pending.valid()) {
    if (x.pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready) finish_switch(x);
    return;
  }
  if (x.shape->frames % long(x.p.assembler.fps)) return;
  x.shape_est = pipeline::shape_current(*x.p.shape, *x.shape, x.p.shape_params);
  x.s.estimated_height_m = x.shape_est.height_m;
  x.s.estimated_sigma_m = x.shape_est.sigma_m;
  // the first usable estimate; later ones when they moved by more than their sigma (and 3 cm)
  const double moved = std::abs(x.shape_est.height_m - x.model->body().shape.height);
  if (x.shape_est.usable && (!x.switched || moved > std::max(0.03, x.shape_est.sigma_m)))
    start_switch(x);
}

void track_frame(Session& x, const ImuFrame& in) {
  if (x.start_pending) start_stream(x, in);
  pipeline::tracker_step(*x.model, x.ts, in, x.out);
  follow_shape(x, in);
  bool finite = x.out.root_w.allFinite();
  for (const Mat3& R : x.out.R_local) finite &= R.allFinite();
  x.s.nonfinite_out += !finite;
  send_outputs(x);
  x.lat.add((steady_seconds() - x.frame.trigger_arrival_s) * 1e6);
  if (x.recording) {
    x.rec.motion.R_local.insert(x.rec.motion.R_local.end(), x.out.R_local.begin(),
                                x.out.R_local.end());
    x.rec.motion.root_w.push_back(x.out.root_w);
    x.rec.times.push_back(float(x.frame.t_s));
    x.rec.flags.insert(x.rec.flags.end(), x.frame.flag.begin(), x.frame.flag.end());
    x.rec.input.frames.push_back(in);
    const JournalRecord r = journal_record(x.frame.t_s, x.out, x.frame.flag, in);
    std::fwrite(&r, sizeof r, 1, x.journal);
    if (x.s.frames % 60 == 59) std::fflush(x.journal);  // at most a second lost to a kill
  }
  ++x.s.frames;
  x.ctl.frames = x.s.frames;
}

// Live calibration of raw sensors (digest 6.3) until it is done; true while it goes on
bool calibrating(Session& x) {
  if (x.cal) return false;
  ++x.s.calibration_frames;
  if (!x.prompted) std::fprintf(stderr, "%s\n", x.lcs.last_message.c_str()), x.prompted = true;
  if (live_calibration_feed(x.p.calibration, x.lcs, x.frame.raw)) {
    std::fprintf(stderr, "%s\n", x.lcs.last_message.c_str());
    if (x.lcs.phase == LiveCalibrationState::done) {
      x.cal = x.lcs.result;
      if (!x.calibration_out.empty())
        pipeline::save_calibration(x.calibration_out, *x.cal),
            std::fprintf(stderr, "wrote %s\n", x.calibration_out.c_str());
      x.start_pending = true;  // the user stands in the calibration pose
    }
  }
  return true;
}

// One assembled frame: calibrated sensors go straight to tracking; raw ones are recorded, then
// calibrate first, honour a heading reset, and are mapped into M
void process_frame(Session& x) {
  const AssembledFrame& f = x.frame;
  if (f.calibrated) {
    ImuFrame in;
    in.R_mb = f.raw.R_is, in.acc_m = f.raw.acc_s, in.gyro_m = f.raw.gyro_s;
    return track_frame(x, in);
  }
  if (x.recording) x.rec.raw.push_back(f.raw);
  if (calibrating(x)) return;
  if (x.ctl.heading_reset.exchange(false)) {
    const double deg = pipeline::heading_reset(*x.cal, f.raw, x.p.calibration.calib.npose);
    ++x.s.heading_resets;
    std::fprintf(stderr, "\nheading reset: largest correction %.1f deg\n", deg);
  }
  track_frame(x, pipeline::apply_calibration(*x.cal, f.raw));
}

// One turn of the loop: poll the source, assemble and process frames, serve the viewers, print
// the status line; false when the session should end
bool poll_once(Session& x) {
  x.samples.clear();
  const bool alive = x.src.poll(0.005, x.samples);
  if (x.src.device_count() != x.bound_devices)
    assembler_bind(x.as, x.map, x.src), x.bound_devices = x.src.device_count();
  const double now = steady_seconds();
  if (!x.samples.empty()) x.last_data = now;
  // frames are taken out after every sample: a backlog (the tracker or the sender stalled) must
  // not overrun the assembler's rings
  for (const SensorSample& smp : x.samples) {
    assembler_push(x.p.assembler, x.as, smp);
    // bounded even if the assembler misbehaved: no sample may stall the loop (and Ctrl-C)
    for (int k = 0; k < 4 * AssemblerState::kRing && assembler_next(x.p.assembler, x.as, x.frame);
         ++k)
      process_frame(x);
  }
  if (x.ws) x.ws->service();
  LiveSummary& s = x.s;
  if (!x.rss_taken && s.frames >= 600)
    s.rss_kb_start = resident_kb(), x.rss_taken = true;  // warmed up
  if (x.p.status_period_s > 0 && now - x.last_status >= x.p.status_period_s) {
    for (int i = 0; i < kImus; ++i) s.site[size_t(i)] = x.as.site[size_t(i)].stats;
    s.malformed = x.src.stats().malformed;
    const double fps =
        double(s.frames + s.calibration_frames - x.status_frames) / (now - x.status_frames_t);
    char body[96] = "";  // --height auto: what the body is (no allocation)
    if (x.switched)
      std::snprintf(body, sizeof body, " | body %.0f cm (from the sensors)",
                    x.model->body().shape.height * 100);
    else if (x.shape)
      std::snprintf(body, sizeof body, " | body: estimating, %.0f +- %.0f cm",
                    x.shape_est.height_m * 100, x.shape_est.sigma_m * 100);
    status_line(s, fps, x.lat, x.cal || x.frame.calibrated ? "tracking" : "calibrating", body);
    x.last_status = x.status_frames_t = now;
    x.status_frames = s.frames + s.calibration_frames;
  }
  return alive && !(x.p.max_frames > 0 && s.frames >= x.p.max_frames) &&
         !(x.p.idle_stop_s > 0 && now - x.last_data > x.p.idle_stop_s);
}

// The session's counters, from the assembler, the source, the tracker and the outputs
void summarise(Session& x) {
  LiveSummary& s = x.s;
  for (int i = 0; i < kImus; ++i) {
    s.site[size_t(i)] = x.as.site[size_t(i)].stats;
    s.held += s.site[size_t(i)].held, s.lost += s.site[size_t(i)].lost,
        s.nonfinite_in += s.site[size_t(i)].nonfinite;
  }
  s.late = x.as.late, s.unmapped = x.as.unmapped;
  s.malformed = x.src.stats().malformed, s.datagrams = x.src.stats().datagrams,
  s.samples = x.src.stats().samples;
  s.physics_fallbacks = x.ts.physics_fallbacks;
  s.calibration_retries = x.lcs.retries;
  s.ws_dropped = x.ws ? x.ws->dropped_frames() : 0;
  std::tie(s.median_us, s.p99_us) = x.lat.percentiles();
  s.rss_kb_end = resident_kb();
  s.calibration = x.cal;
}

// The --record files of the output and the tracker's input (BVH, SMPL npz, _sensors.npz), from a
// session or recovered from its journal
void write_session_files(const std::string& prefix, double fps, io::LengthUnit unit,
                         const body::UserBody& body, const body::BodySpec& spec, Recorder& rec) {
  rec.motion.fps = fps;
  rec.motion.shape = body.shape;
  io::BvhWriteParams bw;
  bw.unit = unit;
  io::write_bvh_file(prefix + ".bvh", rec.motion, bw);
  const std::int64_t n = std::int64_t(rec.times.size());
  io::write_smpl_npz(
      prefix + ".npz", rec.motion, body, spec,
      {io::npy_f32("time", rec.times, {n}), io::npy_u8("site_flags", rec.flags, {n, kImus})});
  rec.input.fps = fps;
  rec.input.height_m = body.shape.height;
  rec.input.age = spec.age, rec.input.sex = spec.sex;
  io::write_imu_recording_npz(prefix + "_sensors.npz", rec.input);
  std::fprintf(stderr, "wrote %s.bvh, %s.npz, %s_sensors.npz", prefix.c_str(), prefix.c_str(),
               prefix.c_str());
}

// The --record files, whatever stopped the session: BVH and SMPL npz of the output, the tracker's
// input, and the raw sensors with their calibration
void write_recording(Session& x) {
  const LiveParams& p = x.p;
  const pipeline::TrackerModel& model = *x.model;
  Recorder& rec = x.rec;
  body::BodySpec spec = p.wearer;  // the real wearer (was always written as a male of unknown age)
  spec.height_m = model.body().shape.height;
  write_session_files(p.record_prefix, p.assembler.fps, p.bvh_unit, model.body(), spec, rec);
  if (x.cal && !rec.raw.empty()) {  // raw sensors as read (calibration phase included), for psp
                                    // calibrate / track
    io::ImuRecording raw;
    raw.fps = p.assembler.fps;
    raw.calibrated = false;
    raw.height_m = model.body().shape.height;
    raw.age = spec.age, raw.sex = spec.sex;
    raw.frames.reserve(rec.raw.size());
    for (const auto& f : rec.raw) {  // mixed acceleration kinds -> what an accelerometer reads
                                     // (specific force in S)
      const RawImuFrame r =
          pipeline::raw_from_calibrated(*x.cal, pipeline::apply_calibration(*x.cal, f));
      raw.frames.push_back(ImuFrame{r.R_is, r.acc_s, r.gyro_s});
    }
    io::write_imu_recording_npz(p.record_prefix + "_raw.npz", raw);
    pipeline::save_calibration(p.record_prefix + "_calibration.json", *x.cal);
    std::fprintf(stderr, ", %s_raw.npz, %s_calibration.json", p.record_prefix.c_str(),
                 p.record_prefix.c_str());
  }
  std::fprintf(stderr, "\n");
}

}  // namespace

LiveSummary run_live(const pipeline::TrackerModel& model, SensorSource& src, const SensorMap& map,
                     std::optional<pipeline::Calibration> cal, const LiveParams& p,
                     LiveControl& ctl, const std::string& calibration_out) {
  std::string err;
  if (!p.validate(&err)) throw Error("live: " + err);
  Session x(model, src, map, p, ctl, calibration_out, std::move(cal));
  open_session(x);
  while (!ctl.stop && poll_once(x)) {
  }
  if (p.status_period_s > 0) std::fprintf(stderr, "\n");
  summarise(x);
  if (x.recording && x.s.frames > 0) write_recording(x);
  if (x.journal) {  // the files are written (or there was nothing to record): the journal goes
    std::fclose(x.journal);
    x.journal = nullptr;
    std::remove((p.record_prefix + ".journal").c_str());
  }
  return x.s;
}

long recover_session(const std::string& prefix) {
  const std::string path = prefix + ".journal";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open (a session that ended normally removes its journal)");
  std::string magic, header;
  std::getline(in, magic);
  std::getline(in, header);
  if (magic != kJournalMagic) throw Error(path + ": not a psp live journal");
  nlohmann::json h;
  body::BodySpec spec;
  double fps = 60;
  int unit = 0;
  try {
    h = nlohmann::json::parse(header);
    spec.height_m = h.at("wearer").at("height_m").get<double>();
    spec.age = h.at("wearer").at("age").get<double>();
    spec.sex = h.at("wearer").at("sex").get<std::string>().at(0);
    fps = h.at("fps").get<double>();
    unit = h.at("bvh_unit").get<int>();
  } catch (const std::exception& e) {
    throw Error(path + ": header: " + e.what());
  }
  const body::UserBody body = body::body_from_json(h.at("body"), path + ": body");
  Recorder rec;
  JournalRecord r;
  while (in.read(reinterpret_cast<char*>(&r), sizeof r)) {  // a torn last record is left out
    for (int j = 0; j < body::kNumJoints; ++j) {
      const float* q = r.q_local[j];
      rec.motion.R_local.push_back(Quat(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix());
    }
    rec.motion.root_w.push_back(Vec3(r.root_w[0], r.root_w[1], r.root_w[2]));
    rec.times.push_back(float(r.t_s));
    rec.flags.insert(rec.flags.end(), r.flags, r.flags + kImus);
    ImuFrame f;
    for (int i = 0; i < kImus; ++i) {
      const float* v = r.input[i];
      f.R_mb[size_t(i)] = Quat(v[0], v[1], v[2], v[3]).normalized().toRotationMatrix();
      f.acc_m[size_t(i)] = Vec3(v[4], v[5], v[6]);
      f.gyro_m[size_t(i)] = Vec3(v[7], v[8], v[9]);
    }
    rec.input.frames.push_back(f);
  }
  if (rec.times.empty()) throw Error(path + ": no complete frame recorded");
  write_session_files(prefix, fps, io::LengthUnit(unit), body, spec, rec);
  std::fprintf(stderr, " (recovered from %s)\n", path.c_str());
  return long(rec.times.size());
}

}  // namespace psp::live
