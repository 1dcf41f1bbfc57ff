// psp live --source udp:PORT|slimevr[:PORT]|replay:FILE[@SPEED] --height CM [...]: real-time
// tracking from live sensors (docs/live.md), VMC / WebSocket out, the session recorded.
// psp send FILE --to udp:HOST:PORT|slimevr:HOST:PORT [--loss P --jitter MS --drop S:T0:T1]: the
// test and demo sender.
#include <fmt/format.h>

#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "apps/psp/commands.h"
#include "apps/psp/height_option.h"
#include "core/error.h"
#include "io/data_dir.h"
#include "live/live_loop.h"
#include "live/sender.h"
#include "live/sensor_assign.h"
#include "pipeline/calibration.h"
#include "pipeline/offline.h"
#include "pipeline/tracker.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct LiveArgs {
  std::string allow;
  std::string start = "auto";
  std::string source, map, calibration, vmc, record, models, method = "psp", body_file, sex = "m",
                                                             ref = "pelvis", out_unit = "cm";
  HeightOption height;
  double age = -1, status = 1, idle_stop = 0, lag_ms = 35, max_motion = 8;
  int ws = -1, max_hold = 6;
  long max_frames = 0;
  bool assign = false, no_physics = false, no_mirror = false, per_sensor = false, npose = false,
       json = false;
};

live::LiveControl* g_control = nullptr;
extern "C" void on_signal(int sig) {
  if (!g_control) return;
  if (sig == SIGUSR1)
    g_control->heading_reset = true;
  else
    g_control->stop = true;
}

void print_summary(const live::LiveSummary& s, bool json) {
  if (json) {
    std::printf(
        "{\"frames\": %ld, \"calibration_frames\": %ld, \"held\": %ld, \"lost\": %ld, \"late\": "
        "%ld, \"malformed\": %ld, "
        "\"datagrams\": %ld, \"nonfinite_out\": %ld, \"physics_fallbacks\": %ld, \"vmc_sent\": "
        "%ld, "
        "\"median_us\": %.1f, \"p99_us\": %.1f, \"rss_kb_start\": %ld, \"rss_kb_end\": %ld, "
        "\"estimated_height_m\": %.4f, \"estimated_sigma_m\": %.4f, \"body_switch_s\": %.2f, "
        "\"body_switches\": %ld}\n",
        s.frames, s.calibration_frames, s.held, s.lost, s.late, s.malformed, s.datagrams,
        s.nonfinite_out, s.physics_fallbacks, s.vmc_sent, s.median_us, s.p99_us, s.rss_kb_start,
        s.rss_kb_end, s.estimated_height_m, s.estimated_sigma_m, s.body_switch_s, s.body_switches);
    return;
  }
  std::printf(
      "psp live: %ld frames tracked (%ld calibrating); latency arrival -> outputs median %.2f ms, "
      "p99 %.2f ms\n",
      s.frames, s.calibration_frames, s.median_us / 1000, s.p99_us / 1000);
  std::printf(
      "  site-frames held %ld, lost %ld; late samples %ld; malformed datagrams %ld of %ld; "
      "non-finite outputs %ld; "
      "physics fallbacks %ld; VMC frames %ld; memory %s\n",
      s.held, s.lost, s.late, s.malformed, s.datagrams, s.nonfinite_out, s.physics_fallbacks,
      s.vmc_sent,
      s.rss_kb_start > 0 ? fmt::format("{} -> {} kB", s.rss_kb_start, s.rss_kb_end).c_str()
                         : fmt::format("{} kB (measured from frame 600)", s.rss_kb_end).c_str());
  if (s.estimated_height_m > 0)
    std::printf("  stature from the sensors %.1f cm +- %.1f cm; %s\n", s.estimated_height_m * 100,
                s.estimated_sigma_m * 100,
                s.body_switch_s >= 0 ? fmt::format("tracked on it from {:.0f} s ({} switches)",
                                                   s.body_switch_s, s.body_switches)
                                           .c_str()
                                     : "not usable yet: the body was not switched");
  for (int i = 0; i < kImus; ++i)
    std::printf("  %-16s samples %ld, held %ld, lost %ld, late %ld\n", kImuNames[size_t(i)],
                s.site[size_t(i)].samples, s.site[size_t(i)].held, s.site[size_t(i)].lost,
                s.site[size_t(i)].late);
}

void run_live_cmd(const LiveArgs& a) {
  // every option checked before anything starts (a bad --vmc host failed after the banner)
  if (!a.vmc.empty()) net::parse_endpoint(a.vmc, "--vmc");
  const io::LengthUnit bvh_unit = io::parse_length_unit(a.out_unit);
  if (bvh_unit == io::LengthUnit::kAuto) throw Error("--out-unit must be m, cm, mm or in");
  const net::AllowList allow =
      a.allow.empty() ? net::AllowList{} : net::AllowList::parse(a.allow, "--allow");
  std::unique_ptr<live::SensorSource> src = live::open_source(a.source);
  src->set_allow(allow);
  // --height auto, or no body at all: start on the population's middle, switch once the sensors
  // show the stature (pipeline/shape_estimate.h)
  std::optional<body::BodySpec> wearer =
      src->recording() ? io::recorded_wearer(*src->recording()) : std::nullopt;
  const bool auto_height =
      a.height.automatic || (a.body_file.empty() && a.height.cm <= 0 && !wearer);
  std::optional<pipeline::ShapeModel> shape;
  live::LiveParams p;
  if (auto_height) {
    shape = pipeline::load_shape_model(io::resolve_model_dir(a.models), p.assembler.fps);
    wearer = body::BodySpec{p.shape_params.prior_mean_m, -1, a.sex[0]};
    p.shape = &*shape;
  }
  const auto [spec, body] = body::choose_body(
      {a.body_file, auto_height ? 0 : a.height.cm / 100, a.age, a.sex[0]}, wearer);
  pipeline::TrackerParams tp;
  tp.method = pipeline::parse_method(a.method);
  tp.physics = !a.no_physics;
  if (a.no_mirror) tp.mirror_average = false;
  const pipeline::TrackerModel model(io::resolve_model_dir(a.models), body, tp);

  live::LiveControl control;
  g_control = &control;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGUSR1, on_signal);

  live::SensorMap map;
  if (a.assign) {
    map = live::assign_sensors(*src, {}, stderr, &control.stop);
    if (!a.map.empty())
      live::save_sensor_map(a.map, map), std::fprintf(stderr, "wrote %s\n", a.map.c_str());
  } else if (!a.map.empty()) {
    map = live::load_sensor_map(a.map);
  }
  std::optional<pipeline::Calibration> cal;
  std::string cal_out;
  if (!a.calibration.empty() && fs::exists(a.calibration))
    cal = pipeline::load_calibration(a.calibration);
  else
    cal_out = a.calibration;

  p.assembler.lag_s = a.lag_ms / 1000;
  p.assembler.max_hold_frames = a.max_hold;
  p.calibration.calib.per_sensor = a.per_sensor;
  p.calibration.calib.npose = a.npose;
  p.start = pipeline::parse_start_pose(a.start);
  p.calibration.calib.max_motion_deg = a.max_motion;
  p.calibration.calib.reference = -1;
  for (int i = 0; i < kImus; ++i)
    if (a.ref == kImuNames[size_t(i)]) p.calibration.calib.reference = i;
  if (p.calibration.calib.reference < 0) throw Error("--ref " + a.ref + ": not a sensor site");
  p.vmc = a.vmc;
  p.ws_port = a.ws;
  p.record_prefix = a.record;
  p.bvh_unit = bvh_unit;
  p.wearer = spec;
  p.status_period_s = a.status;
  p.idle_stop_s = a.idle_stop;
  p.max_frames = a.max_frames;
  std::fprintf(stderr,
               "psp live: %s; %s on %s%s%s (Ctrl-C stops and writes the recording; kill -USR1 %d "
               "or 'r' + Enter: heading reset)\n",
               src->describe().c_str(), pipeline::method_name(tp.method), body.describe.c_str(),
               a.vmc.empty() ? "" : (", VMC to " + a.vmc).c_str(),
               a.ws >= 0 ? (", WebSocket on " + std::to_string(a.ws)).c_str() : "", int(getpid()));
  std::thread([&control] {  // keyboard: r = heading reset, q = stop (detached: blocks on stdin)
    std::string line;
    while (std::getline(std::cin, line)) {
      if (line == "r") control.heading_reset = true;
      if (line == "q") control.stop = true;
    }
  })
      .detach();
  const live::LiveSummary s = live::run_live(model, *src, map, cal, p, control, cal_out);
  g_control = nullptr;
  print_summary(s, a.json);
}

struct SendArgs {
  std::string recording, to;
  std::vector<std::string> drops;
  live::SendParams p;
  bool per_frame = false;
};

void run_send(const SendArgs& a) {
  const io::ImuRecording rec = io::read_imu_recording(a.recording);
  live::SendParams p = a.p;
  p.per_sample = !a.per_frame;
  for (const auto& d : a.drops) p.drops.push_back(live::parse_drop(d));
  std::fprintf(stderr, "psp send: %zu frames to %s at %.1fx, loss %.0f %%, jitter %.0f ms\n",
               rec.frames.size(), a.to.c_str(), p.speed, p.loss * 100, p.jitter_ms);
  const live::SendSummary s = live::send_recording(rec, a.to, p);
  std::printf("psp send: %ld frames, %ld datagrams (%ld lost), %ld samples dropped, %.1f s\n",
              s.frames, s.datagrams, s.lost, s.dropped_samples, s.seconds);
}

}  // namespace

void add_recover(CLI::App& app) {
  auto prefix = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "recover",
      "write a killed psp live session's --record files from its journal (PREFIX.journal)");
  cmd->add_option("prefix", *prefix, "the --record PREFIX of the session")->required();
  cmd->callback([prefix] {
    const long n = live::recover_session(*prefix);
    std::printf("recovered %ld frames (%.1f s) into %s.bvh, %s.npz, %s_sensors.npz\n", n,
                double(n) / 60, prefix->c_str(), prefix->c_str(), prefix->c_str());
  });
}

void add_live(CLI::App& app) {
  auto a = std::make_shared<LiveArgs>();
  CLI::App* cmd = app.add_subcommand("live", "real-time tracking from live sensors (docs/live.md)");
  cmd->add_option(
         "--source", a->source,
         "udp:PORT (native protocol), slimevr[:PORT] (default 6969) or replay:FILE[@SPEED]")
      ->required();
  cmd->add_option(
      "--allow", a->allow,
      "accept sensor datagrams only from these senders: CIDR[,CIDR...] (e.g. 192.168.1.0/24)");
  cmd->add_option("--map", a->map, "sensor-to-site map (JSON); with --assign, where to save it");
  cmd->add_flag("--assign", a->assign,
                "assign sensors to sites interactively (turn each when asked)");
  add_height_option(*cmd, a->height,
                    "stature in cm, or auto: start on 145 cm and switch to the stature the sensors "
                    "show once confident (the default without --body / --height)");
  cmd->add_option("--age", a->age, "age in years (realistic MPFB2 body)");
  cmd->add_option("--sex", a->sex, "m or f")->check(CLI::IsMember({"m", "f"}));
  cmd->add_option("--body", a->body_file, "a body file from psp body --json");
  cmd->add_option("--method", a->method, "pip, pnp, pnp+r or psp")->capture_default_str();
  cmd->add_flag("--no-physics", a->no_physics, "no physics optimizer");
  cmd->add_flag("--no-mirror-average", a->no_mirror,
                "psp: skip the mirrored network pass (half the network time, 2-6 % more joint "
                "error on val; docs/tracker.md)");
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->add_option("--calibration", a->calibration,
                  "calibration JSON: used if it exists, else calibrated live and written there");
  cmd->add_flag(
      "--per-sensor", a->per_sensor,
      "6-axis sensors (SlimeVR): align each sensor (all held together) instead of one reference");
  cmd->add_flag("--npose", a->npose, "calibrate from an N-pose instead of a T-pose");
  cmd->add_option("--start", a->start,
                  "the pose tracking starts from: auto (the calibration pose after a live "
                  "calibration, else standing), tpose, npose, standing (as the first frame's "
                  "sensors show it)")
      ->capture_default_str();
  cmd->add_option("--ref", a->ref, "the alignment's reference sensor")->capture_default_str();
  cmd->add_option("--max-motion", a->max_motion, "stillness limit of the calibration, degrees")
      ->capture_default_str();
  cmd->add_option(
         "--vmc", a->vmc,
         "send VMC (OSC) to HOST:PORT; --vmc alone: 127.0.0.1:39539, where receivers listen")
      ->expected(0, 1)
      ->default_str("127.0.0.1:39539");
  cmd->add_option("--ws", a->ws, "WebSocket port for the browser viewer");
  cmd->add_option("--record", a->record,
                  "record the session: PREFIX.bvh, PREFIX.npz, PREFIX_sensors.npz (+ _raw.npz, "
                  "_calibration.json); PREFIX.journal meanwhile, for psp recover after a kill");
  cmd->add_option("--out-unit", a->out_unit, "length unit of PREFIX.bvh: m (Blender), cm, mm, in")
      ->capture_default_str();
  cmd->add_option("--lag-ms", a->lag_ms, "wait this long for late samples before holding a sensor")
      ->capture_default_str();
  cmd->add_option("--max-hold", a->max_hold,
                  "frames a missing sensor is extrapolated before it counts as lost")
      ->capture_default_str();
  cmd->add_option("--status", a->status, "status line period, s (0: none)")->capture_default_str();
  cmd->add_option("--idle-stop", a->idle_stop,
                  "stop after this many seconds without data (0: never)");
  cmd->add_option("--max-frames", a->max_frames, "stop after this many tracked frames");
  cmd->add_flag("--json", a->json, "print the summary as JSON");
  cmd->callback([a] { run_live_cmd(*a); });

  auto s = std::make_shared<SendArgs>();
  CLI::App* snd = app.add_subcommand(
      "send", "stream a recording to psp live (native protocol or emulated SlimeVR trackers)");
  snd->add_option("recording", s->recording, "recording (.npz or .csv)")->required();
  snd->add_option("--to", s->to, "udp:HOST:PORT or slimevr:HOST:PORT")->required();
  snd->add_option("--loss", s->p.loss, "probability a datagram is lost")
      ->check(CLI::Range(0.0, 0.99));
  snd->add_option("--jitter", s->p.jitter_ms, "random delay per datagram up to MS (reorders)")
      ->check(CLI::Range(0.0, 1000.0));
  snd->add_option("--drop", s->drops,
                  "SENSOR:T0:T1: the sensor sends nothing from T0 to T1 s (repeatable)");
  snd->add_option("--speed", s->p.speed, "1 = real rate")->capture_default_str();
  snd->add_flag("--per-frame", s->per_frame,
                "one datagram per frame of six samples (default: one per sample)");
  snd->add_option("--seed", s->p.seed, "loss / jitter seed")->capture_default_str();
  snd->add_option("--max-frames", s->p.max_frames, "send at most this many frames");
  snd->add_option("--repeat", s->p.repeat,
                  "send the recording this many times back to back (soak tests)")
      ->check(CLI::Range(1, 1000000));
  snd->callback([s] { run_send(*s); });
}

}  // namespace psp::apps
