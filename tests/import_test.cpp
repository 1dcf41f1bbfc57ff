// psp import end to end (issue 15): the committed child recording as raw sensors (psp make-raw),
// written in a vendor's layout at 200 Hz in g and deg/s, comes back through psp import, the
// T-pose calibration and the tracker to within 2 deg of tracking the clean 60 Hz raw recording.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "eval/pose_metrics.h"
#include "gait_fixture.h"
#include "io/data_dir.h"
#include "io/imu_recording.h"
#include "io/sensor_streams.h"
#include "pipeline/calibration.h"
#include "pipeline/offline.h"
#include "test_util.h"

namespace psp {
namespace {

namespace fs = std::filesystem;
const std::string kSource = PSP_SOURCE_DIR;
constexpr double kG = 9.80665, kDeg = 3.14159265358979323846 / 180;
const char* kVendor[kImus] = {"LeftForeArm", "RightForeArm", "LeftShank",
                              "RightShank",  "Head",         "Sacrum"};

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("psp-import-test-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

// the raw recording's sensors at `rate`, in the vendor's units; a field in I for the magnetometer
std::array<io::SensorStream, kImus> upsampled(const io::ImuRecording& raw, double rate) {
  std::array<io::SensorStream, kImus> out;
  const Vec3 field_i(0.2, -0.4, 0.3);  // dips below the horizon, as in Europe
  for (int i = 0; i < kImus; ++i) {
    io::SensorStream s;
    for (size_t t = 0; t < raw.frames.size(); ++t) {
      const ImuFrame& f = raw.frames[t];  // raw: R_mb holds R_IS, acc_m specific force in S
      s.t_s.push_back(double(t) / raw.fps);
      s.q.push_back(Quat(f.R_mb[size_t(i)]).normalized());
      s.acc.push_back(f.acc_m[size_t(i)]);
      s.gyro.push_back(f.gyro_m[size_t(i)]);
      s.mag.push_back(f.R_mb[size_t(i)].transpose() * field_i);
    }
    out[size_t(i)] = io::resample_stream(s, rate);
  }
  return out;
}

void write_table(const fs::path& path, const std::array<io::SensorStream, kImus>& s, bool quats) {
  std::ofstream f(path);
  f << "time_ms";
  for (const char* v : kVendor) {
    for (const char* ch : {"acc", "gyro", "mag"})
      for (const char* ax : {"x", "y", "z"}) f << '\t' << v << '_' << ch << '_' << ax;
    if (quats)
      for (const char* ax : {"w", "x", "y", "z"}) f << '\t' << v << "_q" << ax;
  }
  f << '\n';
  f.precision(9);
  for (size_t t = 0; t < s[0].t_s.size(); ++t) {
    f << s[0].t_s[t] * 1000;
    for (int i = 0; i < kImus; ++i) {
      const io::SensorStream& x = s[size_t(i)];
      const Vec3 a = x.acc[t] / kG, w = x.gyro[t] / kDeg;  // g and deg/s, as vendors write them
      f << '\t' << a.x() << '\t' << a.y() << '\t' << a.z() << '\t' << w.x() << '\t' << w.y() << '\t'
        << w.z() << '\t' << x.mag[t].x() << '\t' << x.mag[t].y() << '\t' << x.mag[t].z();
      if (quats)
        f << '\t' << x.q[t].w() << '\t' << x.q[t].x() << '\t' << x.q[t].y() << '\t' << x.q[t].z();
    }
    f << '\n';
  }
}

void write_map(const fs::path& path, bool quats) {
  std::ofstream f(path);
  f << R"({"delimiter": "tab", "time": {"column": "time_ms", "unit": "ms"}, "acc_unit": "g",)"
    << R"( "gyro_unit": "deg/s", "sensors": {)";
  for (int i = 0; i < kImus; ++i) {
    const std::string v = kVendor[i];
    auto cols = [&](const char* ch) {
      return "[\"" + v + "_" + ch + "_x\", \"" + v + "_" + ch + "_y\", \"" + v + "_" + ch + "_z\"]";
    };
    f << (i ? ", " : "") << '"' << kImuNames[size_t(i)] << "\": {\"name\": \"" << v
      << "\", \"acc\": " << cols("acc") << ", \"gyro\": " << cols("gyro")
      << ", \"mag\": " << cols("mag");
    if (quats)
      f << ", \"quat\": [\"" << v << "_qw\", \"" << v << "_qx\", \"" << v << "_qy\", \"" << v
        << "_qz\"]";
    f << "}";
  }
  f << "}}\n";
}

// the BIDS-motion layout: channels.tsv + motion.json + a header-less motion.tsv, times in a
// LATENCY channel, and a tracked point PSP has no site for (ignored)
void write_bids(const fs::path& dir, const std::array<io::SensorStream, kImus>& s,
                bool quats = true) {
  fs::create_directories(dir);
  const std::string stem = (dir / "sub-01_task-walk_tracksys-imu").string();
  std::ofstream c(stem + "_channels.tsv"), m(stem + "_motion.tsv"), j(stem + "_motion.json");
  c << "name\tcomponent\ttype\ttracked_point\tunits\n";
  c << "t\tn/a\tLATENCY\tn/a\ts\n";
  const char* kQ[] = {"quat_x", "quat_y", "quat_z", "quat_w"};
  for (int i = 0; i < kImus + 1; ++i) {
    const std::string v = i < kImus ? kVendor[i] : "LeftThigh";
    for (const char* ax : {"x", "y", "z"}) {
      c << v << "_acc_" << ax << '\t' << ax << "\tACCEL\t" << v << "\tg\n";
      c << v << "_gyr_" << ax << '\t' << ax << "\tGYRO\t" << v << "\tdeg/s\n";
    }
    if (quats)
      for (const char* q : kQ) c << v << '_' << q << '\t' << q << "\tORNT\t" << v << "\tn/a\n";
    else
      for (const char* ax : {"x", "y", "z"})
        c << v << "_mag_" << ax << '\t' << ax << "\tMAGN\t" << v << "\tn/a\n";
  }
  j << R"({"SamplingFrequency": 200, "TaskName": "walk", "TrackingSystemName": "IMU"})"
    << "\n";
  m.precision(9);
  for (size_t t = 0; t < s[0].t_s.size(); ++t) {
    m << s[0].t_s[t];
    for (int i = 0; i < kImus + 1; ++i) {
      const io::SensorStream& x = s[size_t(std::min(i, kImus - 1))];
      const Vec3 a = x.acc[t] / kG, w = x.gyro[t] / kDeg;
      for (int k = 0; k < 3; ++k) m << '\t' << a[k] << '\t' << w[k];
      if (quats)
        m << '\t' << x.q[t].x() << '\t' << x.q[t].y() << '\t' << x.q[t].z() << '\t' << x.q[t].w();
      else
        m << '\t' << x.mag[t].x() << '\t' << x.mag[t].y() << '\t' << x.mag[t].z();
    }
    m << '\n';
  }
}

// the x-IMU3 export: one folder per sensor named by body part (x-io's CSV headers and units)
void write_ximu3(const fs::path& dir, const std::array<io::SensorStream, kImus>& s) {
  const char* kFolder[kImus] = {"left-forearm",    "right-forearm", "left-lower-leg",
                                "right-lower-leg", "head",          "pelvis"};
  for (int i = 0; i < kImus; ++i) {
    const fs::path d = dir / kFolder[i];
    fs::create_directories(d);
    std::ofstream in(d / "Inertial.csv"), q(d / "Quaternion.csv"), mg(d / "Magnetometer.csv");
    in << "Timestamp (us),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),"
          "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)\n";
    q << "Timestamp (us),W,X,Y,Z\n";
    mg << "Timestamp (us),X (a.u.),Y (a.u.),Z (a.u.)\n";
    in.precision(9), q.precision(9), mg.precision(9);
    const io::SensorStream& x = s[size_t(i)];
    for (size_t t = 0; t < x.t_s.size(); ++t) {
      const long us = std::lround(x.t_s[t] * 1e6) + 917418209;  // a device clock
      const Vec3 a = x.acc[t] / kG, w = x.gyro[t] / kDeg;
      in << us << ',' << w.x() << ',' << w.y() << ',' << w.z() << ',' << a.x() << ',' << a.y()
         << ',' << a.z() << '\n';
      q << us << ',' << x.q[t].w() << ',' << x.q[t].x() << ',' << x.q[t].y() << ',' << x.q[t].z()
        << '\n';
      mg << us << ',' << x.mag[t].x() << ',' << x.mag[t].y() << ',' << x.mag[t].z() << '\n';
    }
  }
}

// tracks a raw recording after calibrating it on its first 3 s (psp make-raw's alignment + T-pose,
// 0.1 s away from the step between them, which resampling spreads) or with a given calibration
std::vector<eval::Pose> calibrate_and_track(io::ImuRecording rec, const pipeline::TrackerModel& m,
                                            const pipeline::Calibration* given = nullptr) {
  const pipeline::Calibration c =
      given ? *given : pipeline::calibrate(pipeline::raw_frames(rec), 0, 54, 66, 174);
  pipeline::calibrate_recording(c, rec);
  const pipeline::TrackResult r =
      pipeline::track_recording(m, rec, false, pipeline::StartPose::tpose);
  std::vector<eval::Pose> out(size_t(r.motion.n_frames()));
  for (size_t t = 0; t < out.size(); ++t)
    std::copy(r.motion.frame(int(t)), r.motion.frame(int(t)) + body::kNumJoints, out[t].begin());
  return out;
}

struct Round {
  double sip_deg = 0, angle_deg = 0;
  size_t frames = 0;
};

enum class Layout { table, bids, ximu3 };

Round round_trip(Layout layout, bool quats = true) {
  const std::string tag = layout == Layout::bids    ? "bids"
                          : layout == Layout::ximu3 ? "ximu3"
                                                    : (quats ? "table_q" : "table");
  const fs::path raw = scratch("raw60.npz"), table = scratch(tag + ".tsv"),
                 map = scratch(tag + "_map.json"), back = scratch(tag + "_back.npz");
  const std::string make = std::string(PSP_BINARY) + " make-raw " + kSource +
                           "/samples/demo_child.npz " + raw.string() + " --seed 5 > /dev/null";
  EXPECT_EQ(std::system(make.c_str()), 0);
  const io::ImuRecording clean = io::read_imu_recording(raw.string());
  std::string input = table.string(), map_opt = " --map " + map.string();
  if (layout == Layout::table) {
    write_table(table, upsampled(clean, 200), quats);
    write_map(map, quats);
  } else {
    input = scratch(tag).string();
    fs::remove_all(input);
    if (layout == Layout::bids)
      write_bids(input, upsampled(clean, 200));
    else
      write_ximu3(input, upsampled(clean, 200));
    map_opt.clear();
  }
  fs::remove(back);
  const std::string imp = std::string(PSP_BINARY) + " import " + input + map_opt + " --out " +
                          back.string() + " > /dev/null 2> " + scratch(tag + ".log").string();
  EXPECT_EQ(std::system(imp.c_str()), 0);
  const io::ImuRecording got = io::read_imu_recording(back.string());
  EXPECT_FALSE(got.calibrated);
  EXPECT_NEAR(double(got.frames.size()), double(clean.frames.size()), 1.0);
  pipeline::TrackerParams tp;
  tp.method =
      pipeline::Method::pnp;  // the estimator on the template: the comparison is the input's
  const pipeline::TrackerModel model(kSource + "/models", body::make_body({1.14, -1, 'f'}), tp);
  const auto a = calibrate_and_track(clean, model), b = calibrate_and_track(got, model);
  const size_t n = std::min(a.size(), b.size());
  const std::vector<eval::Pose> pa(a.begin() + 180, a.begin() + long(n)),
      pb(b.begin() + 180, b.begin() + long(n));
  const eval::PoseErrors e = eval::pose_errors(model.body().shape, pb, pa, 60);
  return {e.sip_deg, e.angle_deg, n};
}

TEST(Import, VendorTableAt200HzInGAndDegreesTracksLikeTheClean60HzRecording) {
  const Round r = round_trip(Layout::table);
  std::printf(
      "[ import ] vendor orientations, 200 Hz, g, deg/s: SIP %.2f deg, angle %.2f deg from the "
      "clean run (%zu frames)\n",
      r.sip_deg, r.angle_deg, r.frames);
  EXPECT_LT(r.sip_deg, 2.0);
  EXPECT_LT(r.angle_deg, 2.0);
}

TEST(Import, BidsMotionAt200HzTracksLikeTheClean60HzRecording) {
  const Round r = round_trip(Layout::bids);
  std::printf("[ import ] BIDS motion, 200 Hz, g, deg/s: SIP %.2f deg, angle %.2f deg\n", r.sip_deg,
              r.angle_deg);
  EXPECT_LT(r.sip_deg, 2.0);
  EXPECT_LT(r.angle_deg, 2.0);
}

TEST(Import, XImu3FoldersAt200HzTrackLikeTheClean60HzRecording) {
  const Round r = round_trip(Layout::ximu3);
  std::printf("[ import ] x-IMU3 folders, 200 Hz, g, deg/s: SIP %.2f deg, angle %.2f deg\n",
              r.sip_deg, r.angle_deg);
  EXPECT_LT(r.sip_deg, 2.0);
  EXPECT_LT(r.angle_deg, 2.0);
}

// Without orientations in the file, psp import fuses them (9-axis ESKF). The input must then be
// physically consistent (make-raw's alignment step turns the pelvis without any angular velocity),
// so the raw sensors here are the clean recording under a known mounting, with a world frame I
// that has gravity along y; the filter's own heading is matched once at the first frame.
TEST(Import, WithoutOrientationsTheFilterFusesThem) {
  const io::ImuRecording clean = io::read_imu_recording(kSource + "/samples/demo_child.npz");
  pipeline::Calibration truth;
  truth.R_mi.fill(Mat3(Eigen::AngleAxisd(0.7, Vec3::UnitY())));
  for (int i = 0; i < kImus; ++i)
    truth.R_sb[size_t(i)] = Mat3(Eigen::AngleAxisd(0.4 + 0.3 * i, Vec3(1, 2, 3 - i).normalized()));
  io::ImuRecording raw = clean;
  raw.calibrated = false;
  for (size_t t = 0; t < raw.frames.size(); ++t) {
    const RawImuFrame r = pipeline::raw_from_calibrated(truth, clean.frames[t]);
    raw.frames[t] = ImuFrame{r.R_is, r.acc_s, r.gyro_s};
  }
  const fs::path table = scratch("vendor.tsv"), map = scratch("map.json"),
                 back = scratch("back.npz");
  write_table(table, upsampled(raw, 200), false);
  write_map(map, false);
  fs::remove(back);
  const std::string imp = std::string(PSP_BINARY) + " import " + table.string() + " --map " +
                          map.string() + " --out " + back.string() + " > /dev/null 2> " +
                          scratch("import9.log").string();
  ASSERT_EQ(std::system(imp.c_str()), 0);
  const io::ImuRecording got = io::read_imu_recording(back.string());
  ASSERT_NEAR(double(got.frames.size()), double(raw.frames.size()), 1.0);
  // the fused orientation against the true one, after one heading match at frame 0 (R_IW)
  pipeline::Calibration fused = truth;
  double worst = 0, sum = 0;
  long count = 0;
  for (int i = 0; i < kImus; ++i) {
    const Mat3 R_iw = raw.frames[0].R_mb[size_t(i)] * got.frames[0].R_mb[size_t(i)].transpose();
    fused.R_mi[size_t(i)] = truth.R_mi[size_t(i)] * R_iw;
    for (size_t t = 0; t < std::min(got.frames.size(), raw.frames.size()); ++t) {
      const double e = Quat(R_iw * got.frames[t].R_mb[size_t(i)])
                           .angularDistance(Quat(raw.frames[t].R_mb[size_t(i)]));
      worst = std::max(worst, e), sum += e, ++count;
    }
  }
  pipeline::TrackerParams tp;
  tp.method = pipeline::Method::pnp;
  const pipeline::TrackerModel model(kSource + "/models", body::make_body({1.14, -1, 'f'}), tp);
  const auto a = calibrate_and_track(raw, model, &truth),
             b = calibrate_and_track(got, model, &fused);
  const size_t n = std::min(a.size(), b.size());
  const eval::PoseErrors e =
      eval::pose_errors(model.body().shape, std::vector<eval::Pose>(b.begin(), b.begin() + long(n)),
                        std::vector<eval::Pose>(a.begin(), a.begin() + long(n)), 60);
  std::printf(
      "[ import ] fused (9-axis ESKF) from 200 Hz: orientation error mean %.2f deg, worst %.2f "
      "deg; "
      "tracked: SIP %.2f deg, angle %.2f deg from the clean run\n",
      sum / double(count) / kDeg, worst / kDeg, e.sip_deg, e.angle_deg);
  EXPECT_LT(sum / double(count) / kDeg, 3.0);
  EXPECT_LT(e.sip_deg, 5.0);
}

// a map that points the gyro at the accelerometer's columns: refused with the sensor and channel
// named, nothing written; --force imports anyway
TEST(Import, BrokenChannelsStopTheImportUnlessForced) {
  const io::ImuRecording clean = io::read_imu_recording(kSource + "/samples/demo_child.npz");
  const fs::path table = scratch("copy.tsv"), map = scratch("copy.json"), out = scratch("copy.npz"),
                 log = scratch("copy.log");
  write_table(table, upsampled(clean, 100), true);
  write_map(map, true);
  std::ifstream in(map);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (size_t k; (k = text.find("_gyro_")) != std::string::npos;) text.replace(k, 6, "_acc_");
  std::ofstream(map) << text;
  fs::remove(out);
  const std::string cmd = std::string(PSP_BINARY) + " import " + table.string() + " --map " +
                          map.string() + " --out " + out.string();
  EXPECT_NE(std::system((cmd + " > /dev/null 2> " + log.string()).c_str()), 0);
  std::ifstream l(log);
  const std::string msg((std::istreambuf_iterator<char>(l)), std::istreambuf_iterator<char>());
  EXPECT_NE(msg.find("psp import: LeftForeArm: gyro: an exact copy of the acc channel"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("--force to import anyway"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(std::system((cmd + " --force > /dev/null 2>&1").c_str()), 0);
  EXPECT_TRUE(fs::exists(out));
}

// the real x-IMU3 recording of ../shared/data (its lower-body folders: pelvis and both shanks
// have PSP sites; the thighs and feet are ignored): 50 Hz, g and deg/s, vendor orientations
TEST(Import, XImu3FolderGivesThePelvisAndShanksAt60Hz) {
  std::string dir;
  try {
    dir = io::resolve_data_dir() + "/imu-real/xio-x-imu3-lower-body";
  } catch (const Error&) {
    GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  }
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " not found: skipped";
  const fs::path out = scratch("ximu3.npz");
  fs::remove(out);
  const std::string cmd = std::string(PSP_BINARY) + " import " + dir + " --out " + out.string() +
                          " > /dev/null 2> " + scratch("ximu3.log").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const io::ImuRecording r = io::read_imu_recording(out.string());
  EXPECT_FALSE(r.calibrated);
  EXPECT_GT(r.frames.size(), 1000u);  // 18.6 s
  for (int i = 0; i < kImus; ++i) {
    const bool present = i == 2 || i == 3 || i == kRootImu;
    const ImuFrame& f = r.frames[r.frames.size() / 2];
    EXPECT_EQ(f.acc_m[size_t(i)].allFinite(), present) << kImuNames[size_t(i)];
    if (!present) continue;
    std::vector<double> g;
    for (const ImuFrame& x : r.frames) g.push_back(x.acc_m[size_t(i)].norm());
    std::nth_element(g.begin(), g.begin() + long(g.size() / 2), g.end());
    EXPECT_NEAR(g[g.size() / 2], 9.81, 0.6) << kImuNames[size_t(i)];  // in m/s^2 now
    EXPECT_NEAR(f.R_mb[size_t(i)].determinant(), 1.0, 1e-6);
  }
}

// The whole way of issue 15's done criterion: a known motion (standing in the N-pose, then a walk,
// tests/gait_fixture.h) as raw 9-axis sensors without orientations under unknown mountings, in
// the BIDS layout at 200 Hz in g and deg/s -> psp import (ESKF fusion) -> psp calibrate --stand
// auto (no T-pose, no alignment) -> tracking from the N-pose, against tracking the clean 60 Hz
// calibrated recording
TEST(Import, BidsWithoutOrientationsFusedCalibratedFromStandingTracksWithin2Deg) {
  test::GaitParams g;
  g.stand_after_s = 1;
  const synth::ImuFrames f = synth::simulate_clean(
      test::npose_then_walk(g), body::embedded_tables().template_body.imu_offsets);
  std::mt19937 rng(15);
  pipeline::Calibration truth;
  truth.R_mi.fill(test::z_up_world(0.8));
  for (auto& R : truth.R_sb) R = test::random_rotation(rng);
  io::ImuRecording clean, raw;
  raw.calibrated = false;
  for (int t = 0; t < f.n_frames(); ++t) {
    const ImuFrame c{f.R_mb[size_t(t)], f.acc_m[size_t(t)], f.gyro_m[size_t(t)]};
    clean.frames.push_back(c);
    const RawImuFrame r = pipeline::raw_from_calibrated(truth, c);
    raw.frames.push_back({r.R_is, r.acc_s, r.gyro_s});
  }
  const fs::path dir = scratch("bids_fused"), back = scratch("bids_fused.npz"),
                 cal = scratch("bids_fused_cal.json");
  fs::remove_all(dir), fs::remove(back), fs::remove(cal);
  write_bids(dir, upsampled(raw, 200), false);
  const std::string log = " > /dev/null 2>> " + scratch("bids_fused.log").string();
  ASSERT_EQ(std::system((std::string(PSP_BINARY) + " import " + dir.string() + " --out " +
                         back.string() + log)
                            .c_str()),
            0);
  ASSERT_EQ(std::system((std::string(PSP_BINARY) + " calibrate " + back.string() +
                         " --stand auto --out " + cal.string() + log)
                            .c_str()),
            0);
  io::ImuRecording got = io::read_imu_recording(back.string());
  pipeline::calibrate_recording(pipeline::load_calibration(cal.string()), got);
  pipeline::TrackerParams tp;
  tp.method = pipeline::Method::pnp;
  const pipeline::TrackerModel model(kSource + "/models", body::make_body({1.77, -1, 'm'}), tp);
  auto poses = [&](const io::ImuRecording& r) {
    const pipeline::TrackResult x =
        pipeline::track_recording(model, r, false, pipeline::StartPose::npose);
    std::vector<eval::Pose> out(size_t(x.motion.n_frames()));
    for (size_t t = 0; t < out.size(); ++t)
      std::copy(x.motion.frame(int(t)), x.motion.frame(int(t)) + body::kNumJoints, out[t].begin());
    return out;
  };
  const auto a = poses(clean), b = poses(got);
  const size_t n = std::min(a.size(), b.size());
  ASSERT_GT(n, 500u);
  const eval::PoseErrors e =
      eval::pose_errors(model.body().shape, std::vector<eval::Pose>(b.begin(), b.begin() + long(n)),
                        std::vector<eval::Pose>(a.begin(), a.begin() + long(n)), 60);
  std::printf(
      "[ import ] BIDS without orientations -> 9-axis fusion -> standing calibration -> "
      "tracking: SIP %.2f deg, angle %.2f deg from the clean run (%zu frames)\n",
      e.sip_deg, e.angle_deg, n);
  EXPECT_LT(e.sip_deg, 2.0);
  EXPECT_LT(e.angle_deg, 2.0);
}

}  // namespace
}  // namespace psp
