// Where tracking starts (issue 15, pipeline/start_pose.h): a recording that starts standing in the
// N-pose, tracked with --start npose or standing, does not begin with a T-pose frame (and with
// tpose it does: the check can fail); psp track writes the analysis CSV, plot and npz arrays.
#include "pipeline/start_pose.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "body/joint_angles.h"
#include "body/kinematics.h"
#include "body/user_body.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "gait_fixture.h"
#include "io/imu_recording.h"
#include "io/npz.h"
#include "pipeline/offline.h"

namespace psp::pipeline {
namespace {

namespace fs = std::filesystem;
const std::string kSource = PSP_SOURCE_DIR;

io::ImuRecording standing_recording() {
  test::GaitParams g;
  g.walk_s = 4;
  const synth::ImuFrames f = synth::simulate_clean(
      test::npose_then_walk(g), body::embedded_tables().template_body.imu_offsets);
  io::ImuRecording rec;
  for (int t = 0; t < f.n_frames(); ++t)
    rec.frames.push_back({f.R_mb[size_t(t)], f.acc_m[size_t(t)], f.gyro_m[size_t(t)]});
  return rec;
}

// the first tracked frame's left forearm direction in the world (at rest it points +x, left)
Vec3 first_left_forearm(const TrackerModel& m, const io::ImuRecording& rec, StartPose s) {
  const TrackResult r = track_recording(m, rec, false, s);
  body::FkFrame fk;
  body::forward_kinematics(r.motion.shape, r.motion.frame(0), r.motion.root_w[0], fk);
  return fk.R_wj[body::kLElbow] * Vec3::UnitX();
}

TEST(StartPose, AStandingRecordingDoesNotBeginWithATPoseFrame) {
  const io::ImuRecording rec = standing_recording();
  TrackerParams tp;
  tp.method = Method::pnp;
  const TrackerModel model(kSource + "/models", body::make_body({1.2, -1, 'f'}), tp);
  for (StartPose s : {StartPose::npose, StartPose::standing, StartPose::automatic}) {
    const Vec3 d = first_left_forearm(model, rec, s);
    EXPECT_LT(d.y(), -0.8) << start_pose_name(s) << ": " << d.transpose();  // arm down
  }
  EXPECT_GT(first_left_forearm(model, rec, StartPose::tpose).x(), 0.8);  // arm out
  EXPECT_THROW(track_recording(model, rec, false, StartPose::ground_truth), Error);
  // the standing pose reads the sensors: a forearm held forward starts forward
  ImuFrame f = rec.frames[0];
  f.R_mb[0] = axis_rotation(1, -M_PI / 2);  // the left arm's +x turned to +z
  const LocalPose R = standing_pose(f);
  body::FkFrame fk;
  body::forward_kinematics(model.body().shape, R.data(), Vec3::Zero(), fk);
  EXPECT_GT((fk.R_wj[body::kLElbow] * Vec3::UnitX()).z(), 0.99);
  EXPECT_THROW(parse_start_pose("sitting"), Error);
}

// pelvis and shanks only (x-IMU3's lower-body set; the forearms and head never report): the legs
// are tracked (each sensor is held or, once gone, rides with the pelvis; the whole frame used to
// be held, and the output stood still), the missing arms hang
TEST(StartPose, APelvisAndShanksOnlyRecordingTracksTheLegs) {
  io::ImuRecording rec = standing_recording();
  for (ImuFrame& f : rec.frames)
    for (int i : {0, 1, 4}) f.R_mb[size_t(i)] = Mat3::Constant(std::nan(""));
  TrackerParams tp;
  tp.method = Method::psp;
  const TrackerModel model(kSource + "/models", body::make_body({1.2, -1, 'f'}), tp);
  const TrackResult r = track_recording(model, rec, false, StartPose::npose);
  const body::MotionAnalysis a = body::analyse_motion(r.motion);
  double lo = 1e9, hi = -1e9;
  for (size_t t = 3 * 60; t < 5 * 60; ++t)
    lo = std::min(lo, a.knee_flexion_deg[t][0]), hi = std::max(hi, a.knee_flexion_deg[t][0]);
  std::printf("[ partial ] pelvis + shanks: left knee flexion %.0f-%.0f deg while walking\n", lo,
              hi);
  EXPECT_GT(hi - lo, 20.0);  // the truth swings 5-60 deg
  body::FkFrame fk;
  body::forward_kinematics(r.motion.shape, r.motion.frame(200), r.motion.root_w[200], fk);
  EXPECT_LT((fk.R_wj[body::kLElbow] * Vec3::UnitX()).y(), -0.7);  // hanging
  EXPECT_EQ(r.nonfinite, long(rec.frames.size()));
}

TEST(StartPose, TrackWritesTheAnalysisCsvPlotAndNpzArrays) {
  const fs::path d = fs::temp_directory_path() / ("psp-start-test-" + std::to_string(::getpid()));
  fs::create_directories(d);
  const std::string rec = (d / "walk.npz").string(), out = (d / "walk_out.npz").string(),
                    csv = (d / "walk.csv").string(), png = (d / "walk_angles.png").string();
  io::write_imu_recording_npz(rec, standing_recording());
  const std::string cmd = std::string(PSP_BINARY) + " track " + rec +
                          " --height 120 --start npose --out " + out + " --csv " + csv +
                          " --plot " + png + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const TextFile t = TextFile::load(csv);
  ASSERT_EQ(t.n_lines(), 1 + 6 * 60);
  EXPECT_EQ(std::string(t.line(0)).rfind("frame,time_s,pelvis_height_m,pelvis_heading_deg,"
                                         "hip_flexion_l_deg",
                                         0),
            0u);
  std::vector<std::string_view> cells;
  std::string row(t.line(300));
  for (char& c : row) c = c == ',' ? ' ' : c;
  split_ws(row, cells);
  ASSERT_EQ(cells.size(), 12u + 72u);
  double v;
  for (const auto& c : cells) EXPECT_TRUE(parse_double(c, v)) << c;
  ASSERT_TRUE(parse_double(cells[2], v));
  EXPECT_GT(v, 0.5);   // the pelvis of a 120 cm body walking, m above the floor (psp: physics
  EXPECT_LT(v, 0.75);  // on the user's body; the baselines' runs on the template's)
  EXPECT_GT(fs::file_size(png), 1000u);
  bool found = false;
  for (const io::NpyArray& a : io::read_npz(out))
    if (a.name == "joints_w") {
      found = true;
      EXPECT_EQ(a.shape, (std::vector<std::int64_t>{6 * 60, 24, 3}));
    }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace psp::pipeline
