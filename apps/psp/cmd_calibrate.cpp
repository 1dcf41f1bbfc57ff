// psp calibrate RAW.npz --align A0:A1 --tpose T0:T1 --out CAL.json [--apply OUT.npz]: the T-pose
// calibration of digest 6.3 on a raw recording (docs/recording.md, `calibrated` = 0): the reference
// sensor held with its axes along the body's (x left, y up, z forward) during the alignment, then
// the T-pose. Or --stand START:END|auto: from standing and walking alone (issue 15,
// pipeline/standing_calibration.h), checked for plausibility. `psp track RAW.npz --calibration
// CAL.json` applies it.
#include <fmt/format.h>

#include <memory>
#include <random>
#include <tuple>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "io/imu_recording.h"
#include "io/output_path.h"
#include "pipeline/calibration.h"
#include "pipeline/standing_calibration.h"

namespace psp::apps {

namespace {

struct CalibrateArgs {
  std::string raw, out, apply, align = "0:1", tpose = "1:3", reference = "pelvis", stand,
                               heading = "walking", pelvis_forward = "-z";
  double max_motion = 8;
  bool npose = false, tpose_stand = false, force = false;
};

Vec3 parse_axis(const std::string& s) {
  if (s.size() == 2 && (s[0] == '+' || s[0] == '-') && s[1] >= 'x' && s[1] <= 'z')
    return Vec3::Unit(s[1] - 'x') * (s[0] == '-' ? -1.0 : 1.0);
  throw Error("--pelvis-forward " + s + ": expected +x, -x, +y, -y, +z or -z");
}

std::pair<int, int> seconds_range(const std::string& s, double fps, const char* opt) {
  const size_t c = s.find(':');
  try {
    if (c == std::string::npos) throw std::invalid_argument(s);
    const double a = std::stod(s.substr(0, c)), b = std::stod(s.substr(c + 1));
    if (!(b > a) || a < 0) throw std::invalid_argument(s);
    return {int(std::lround(a * fps)), int(std::lround(b * fps))};
  } catch (const std::exception&) {
    throw Error(std::string(opt) + " " + s + ": expected START:END in seconds, END > START >= 0");
  }
}

// --stand: the standing pose (N-pose, or T-pose with --tpose-stand) and the walk after it; the
// report on stderr, a failed plausibility check refuses (unless --force)
pipeline::Calibration calibrate_standing(const CalibrateArgs& a, double fps,
                                         const std::vector<RawImuFrame>& raw) {
  pipeline::StandingCalibrationParams sp;
  sp.npose = !a.tpose_stand;
  sp.max_motion_deg = a.max_motion;
  if (a.heading != "walking" && a.heading != "pelvis")
    throw Error("--heading " + a.heading + ": walking or pelvis");
  sp.heading =
      a.heading == "pelvis" ? pipeline::HeadingFrom::pelvis : pipeline::HeadingFrom::walking;
  sp.pelvis_forward_s = parse_axis(a.pelvis_forward);
  int s0, s1;
  if (a.stand == "auto") {
    std::tie(s0, s1) = pipeline::find_standing(raw, fps);
    if (s0 < 0)
      throw Error(a.raw +
                  ": no still second found (every sensor turning slower than 0.5 rad/s): give "
                  "--stand START:END");
  } else {
    std::tie(s0, s1) = seconds_range(a.stand, fps, "--stand");
  }
  pipeline::StandingCalibrationReport rep;
  const pipeline::Calibration c = pipeline::calibrate_standing(raw, fps, s0, s1, sp, &rep);
  for (const std::string& n : rep.notes) std::fprintf(stderr, "psp calibrate: %s\n", n.c_str());
  for (const std::string& m : rep.problems)
    std::fprintf(stderr, "psp calibrate: implausible: %s\n", m.c_str());
  if (!rep.problems.empty() && !a.force)
    throw Error(fmt::format(
        "{}: the calibration is implausible ({} check(s) above); nothing written (--force writes "
        "it anyway)",
        a.raw, rep.problems.size()));
  return c;
}

}  // namespace

void run_calibrate(const CalibrateArgs& a) {
  io::check_output(a.out, {a.raw}, "--out", {".json"});
  if (!a.apply.empty()) io::check_output(a.apply, {a.raw, a.out}, "--apply", {".npz", ".csv"});
  io::ImuRecording rec = io::read_imu_recording(a.raw);
  if (rec.calibrated)
    throw Error(a.raw +
                ": calibrated: the recording says it is calibrated already (set calibrated = 0 for "
                "raw sensors)");
  pipeline::CalibrationParams p;
  p.max_motion_deg = a.max_motion;
  p.npose = a.npose;
  p.reference = -1;
  for (int i = 0; i < kImus; ++i)
    if (a.reference == kImuNames[size_t(i)]) p.reference = i;
  if (p.reference < 0)
    throw Error("--ref " + a.reference + ": not a sensor name (left_forearm, ..., pelvis)");
  const std::vector<RawImuFrame> raw = pipeline::raw_frames(rec);
  pipeline::Calibration c;
  if (!a.stand.empty()) {
    c = calibrate_standing(a, rec.fps, raw);
  } else {
    const auto [a0, a1] = seconds_range(a.align, rec.fps, "--align");
    const auto [t0, t1] = seconds_range(a.tpose, rec.fps, "--tpose");
    c = pipeline::calibrate(raw, a0, a1, t0, t1, p);
  }
  pipeline::save_calibration(a.out, c);
  std::printf("wrote %s (stillness: 95th-percentile movement %.2f deg)\n", a.out.c_str(),
              c.motion_deg);
  if (!a.apply.empty()) {
    pipeline::calibrate_recording(c, rec);
    io::write_imu_recording_npz(a.apply, rec);
    std::printf("wrote %s (calibrated)\n", a.apply.c_str());
  }
}

struct MakeRawArgs {
  std::string in, out;
  unsigned seed = 1;
};

// a calibrated recording as raw sensors would have delivered it: 1 s holding the reference sensor
// (pelvis) along the body's axes, 2 s of T-pose, then the recording; random world alignment and
// sensor mountings from the seed (for demos and tests of psp calibrate)
void run_make_raw(const MakeRawArgs& a) {
  io::check_output(a.out, {a.in}, "OUT", {".npz"});
  const io::ImuRecording in = io::read_imu_recording(a.in);
  if (!in.calibrated) throw Error(a.in + ": already raw");
  std::mt19937 rng(a.seed);
  std::normal_distribution<double> n(0, 1);
  auto random_rotation = [&] {
    return Mat3(Quat(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix());
  };
  pipeline::Calibration truth;
  truth.R_mi.fill(random_rotation());
  for (auto& R : truth.R_sb) R = random_rotation();
  io::ImuRecording out = in;
  out.calibrated = false;
  out.frames.clear();
  out.gt_pose.clear();
  out.gt_trans.clear();
  ImuFrame still;
  for (int i = 0; i < kImus; ++i) {
    still.R_mb[size_t(i)].setIdentity();
    still.acc_m[size_t(i)].setZero();
    still.gyro_m[size_t(i)].setZero();
  }
  std::array<Mat3, body::kNumJoints> tpose;
  tpose.fill(Mat3::Identity());
  const int lead = int(3 * in.fps);
  for (int t = 0; t < lead + int(in.frames.size()); ++t) {
    const bool calib = t < lead;
    RawImuFrame r =
        pipeline::raw_from_calibrated(truth, calib ? still : in.frames[size_t(t - lead)]);
    if (t < int(in.fps))
      r.R_is[kRootImu] = truth.R_mi[0].transpose();  // reference held with R_MS = I
    ImuFrame f;
    f.R_mb = r.R_is, f.acc_m = r.acc_s, f.gyro_m = r.gyro_s;
    out.frames.push_back(f);
    if (!in.gt_pose.empty()) out.gt_pose.push_back(calib ? tpose : in.gt_pose[size_t(t - lead)]);
    if (!in.gt_trans.empty())
      out.gt_trans.push_back(calib ? in.gt_trans[0] : in.gt_trans[size_t(t - lead)]);
  }
  io::write_imu_recording_npz(a.out, out);
  std::printf(
      "wrote %s: raw, 1 s alignment + 2 s T-pose + %zu frames (calibrate with --align 0:1 --tpose "
      "1:3)\n",
      a.out.c_str(), in.frames.size());
}

void add_calibrate(CLI::App& app) {
  auto m = std::make_shared<MakeRawArgs>();
  CLI::App* raw = app.add_subcommand("make-raw",
                                     "simulate raw sensors (random mountings, alignment + T-pose "
                                     "lead-in) from a calibrated recording");
  raw->add_option("in", m->in, "calibrated recording (.npz)")->required();
  raw->add_option("out", m->out, "raw recording to write (.npz)")->required();
  raw->add_option("--seed", m->seed, "seed of the mountings")->capture_default_str();
  raw->callback([m] { run_make_raw(*m); });

  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd =
      app.add_subcommand("calibrate",
                         "calibrate a raw recording: alignment + T-pose (digest 6.3) or standing + "
                         "walking (--stand)");
  cmd->add_option("raw", a->raw, "raw recording (.npz with calibrated = 0)")->required();
  cmd->add_option("--align", a->align,
                  "seconds START:END: the reference sensor held along the body's axes")
      ->capture_default_str();
  cmd->add_option("--tpose", a->tpose, "seconds START:END: standing still in the T-pose")
      ->capture_default_str();
  cmd->add_option("--ref", a->reference, "the reference sensor")->capture_default_str();
  cmd->add_option("--stand", a->stand,
                  "seconds START:END or auto: calibrate from standing (N-pose) and the walk after "
                  "it, no alignment or T-pose needed (sensors in one world frame: 9-axis)");
  cmd->add_flag("--tpose-stand", a->tpose_stand, "with --stand: the standing pose is a T-pose");
  cmd->add_option("--heading", a->heading,
                  "with --stand: the body's heading from the walking (the shanks' swing) or the "
                  "pelvis sensor (--pelvis-forward)")
      ->capture_default_str();
  cmd->add_option("--pelvis-forward", a->pelvis_forward,
                  "with --heading pelvis: the pelvis sensor's axis that points forward")
      ->capture_default_str();
  cmd->add_flag("--force", a->force, "with --stand: write a calibration that failed its checks");
  cmd->add_flag("--npose", a->npose, "the --tpose segment is an N-pose (arms down along the body)");
  cmd->add_option("--max-motion", a->max_motion, "stillness limit in degrees")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "calibration file (JSON)")->required();
  cmd->add_option("--apply", a->apply, "also write the calibrated recording here");
  cmd->callback([a] { run_calibrate(*a); });
}

}  // namespace psp::apps
