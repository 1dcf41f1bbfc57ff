// Acceptance on the shared motion capture (skipped with a message when ../shared/data is absent):
// every file of Bandai dataset 1, HDM05 and CMU subject 5 loads; retargeting fidelity.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "io/data_dir.h"
#include "io/motion_file.h"

namespace psp::io {
namespace {

namespace fs = std::filesystem;

std::string data_or_skip() {
  try {
    return resolve_data_dir();
  } catch (const Error& e) {
    return "";
  }
}

struct Totals {
  int files = 0, within_2cm = 0;
  double err_sum = 0, err_max = 0, worst_lowest = 0;
  long frames = 0;
  std::string worst_file;
};

Totals convert_all(const std::string& dir, const std::string& filter, bool tpose_first) {
  Totals t;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string p = e.path().string(), ext = e.path().extension().string();
    if ((ext != ".bvh" && ext != ".amc") || p.find(filter) == std::string::npos) continue;
    MotionLoadParams lp;
    if (tpose_first) use_tpose_first_frame(lp);
    RetargetReport rep;
    const body::Motion m = load_motion(p, lp, &rep);  // throws on failure: the test fails
    ++t.files;
    t.frames += m.n_frames();
    t.err_sum += rep.mean_bone_error_deg * m.n_frames();
    t.err_max = std::max(t.err_max, rep.max_bone_error_deg);
    t.within_2cm += std::abs(rep.lowest_foot_m) <= 0.02;
    if (std::abs(rep.lowest_foot_m) > std::abs(t.worst_lowest)) {
      t.worst_lowest = rep.lowest_foot_m;
      t.worst_file = p;
    }
  }
  return t;
}

class SharedMocap : public ::testing::TestWithParam<std::tuple<const char*, const char*, bool, int>> {};

TEST_P(SharedMocap, LoadsAndRetargetsFaithfully) {
  const std::string data = data_or_skip();
  if (data.empty()) GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  const auto [archive, filter, tpose_first, expected_files] = GetParam();
  const std::string dir = unpack_archive(data + "/mocap/" + archive);
  const Totals t = convert_all(dir, filter, tpose_first);
  EXPECT_EQ(t.files, expected_files);
  const double mean = t.err_sum / double(t.frames);
  EXPECT_LE(mean, 3.0);
  std::printf("[ data ] %s%s: %d files, %.1f min at 60 Hz, bone direction mean %.3f max %.2f deg, "
              "%d/%d clips with the lowest foot within 2 cm (worst %.1f cm: %s)\n",
              archive, filter, t.files, t.frames / 3600.0, mean, t.err_max, t.within_2cm, t.files,
              100 * t.worst_lowest, fs::path(t.worst_file).filename().c_str());
  EXPECT_GE(t.within_2cm, t.files - 1);
}

INSTANTIATE_TEST_SUITE_P(Datasets, SharedMocap,
                         ::testing::Values(std::make_tuple("bandai-namco-1.tar.xz", "", false, 174),
                                           std::make_tuple("hdm05-cuts.tar.xz", "", false, 288),
                                           std::make_tuple("cmu-iclone-subjects-01-07.tar.xz", "/005/", true, 20)));

}  // namespace
}  // namespace psp::io
