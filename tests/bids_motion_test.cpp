// The BIDS-motion reader (io/bids_motion.h): the channel list maps tracked points onto PSP's sites,
// units and the time base come from the sidecars, and bad files are refused naming file, line and
// field. The round trip through psp import and the tracker: tests/import_test.cpp.
#include "io/bids_motion.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace psp::io {
namespace {

namespace fs = std::filesystem;

fs::path dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("psp-bids-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// two sensors, 100 Hz, acc in m/s^2 and gyro in rad/s, no header line in motion.tsv
fs::path write_small(const fs::path& d, const std::string& channels_extra = "", bool json = true) {
  const std::string stem = (d / "sub-1_task-stand_tracksys-imu").string();
  std::ofstream c(stem + "_channels.tsv");
  c << "name\tcomponent\ttype\ttracked_point\tunits\n";
  for (const char* p : {"LeftShank", "Sacrum"})
    for (const char* t : {"ACCEL", "GYRO"})
      for (const char* ax : {"x", "y", "z"})
        c << p << '_' << t << '_' << ax << '\t' << ax << '\t' << t << '\t' << p << '\t'
          << (t[0] == 'A' ? "m/s^2" : "rad/s") << '\n';
  c << channels_extra;
  if (json) std::ofstream(stem + "_motion.json") << R"({"SamplingFrequency": 100})";
  std::ofstream m(stem + "_motion.tsv");
  for (int t = 0; t < 50; ++t) {
    for (int k = 0; k < 12; ++k) m << (k ? "\t" : "") << (k % 6 == 1 ? 9.81 : 0.01 * (k + t % 3));
    m << '\n';
  }
  return stem + "_motion.tsv";
}

TEST(BidsMotion, TrackedPointsGoToTheirSitesWithUnitsAndRate) {
  const fs::path tsv = write_small(dir("ok"));
  EXPECT_TRUE(is_bids_motion(tsv.string()));
  EXPECT_TRUE(is_bids_motion(tsv.parent_path().string()));  // the folder with one
  const BidsMotion b = read_bids_motion(tsv.parent_path().string());
  EXPECT_EQ(b.columns.size(), 12u);
  EXPECT_EQ(b.map.rate_hz, 100);
  EXPECT_EQ(b.map.acc_unit, AccUnit::m_s2);
  EXPECT_EQ(b.map.gyro_unit, GyroUnit::rad_s);
  ASSERT_TRUE(b.map.sensors[2] && b.map.sensors[kRootImu]);
  EXPECT_EQ(b.map.sensors[2]->acc[1], "LeftShank_ACCEL_y");
  EXPECT_FALSE(b.map.sensors[0]);
  const auto s = read_bids_streams(b);
  ASSERT_TRUE(s[2]);
  ASSERT_EQ(s[2]->t_s.size(), 50u);
  EXPECT_DOUBLE_EQ(s[2]->t_s[10], 0.1);
  EXPECT_DOUBLE_EQ(s[2]->acc[0].y(), 9.81);
  EXPECT_NEAR(s[kRootImu]->gyro[4].z(), 0.01 * (11 + 1), 1e-12);
  // --site: another tracked point on a site, the name match then gives way
  const BidsMotion o = read_bids_motion(tsv.string(), {{kRootImu, "LeftShank"}});
  ASSERT_TRUE(o.map.sensors[kRootImu]);
  EXPECT_EQ(o.map.sensors[kRootImu]->vendor_name, "LeftShank");
}

TEST(BidsMotion, BadFilesNameTheFileLineAndField) {
  auto message = [](const fs::path& p) {
    try {
      read_bids_motion(p.string());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const fs::path bad_unit = write_small(dir("unit"), "Head_ACCEL_x\tx\tACCEL\tHead\tfurlong\n");
  EXPECT_NE(message(bad_unit).find("_channels.tsv:14: units: ACCEL channel Head_ACCEL_x: unit "
                                   "'furlong'"),
            std::string::npos)
      << message(bad_unit);
  const fs::path bad_comp = write_small(dir("comp"), "Head_ACCEL_q\tq\tACCEL\tHead\tg\n");
  EXPECT_NE(message(bad_comp).find(":14: component: 'q' (type accel: x, y or z)"),
            std::string::npos)
      << message(bad_comp);
  const fs::path mixed = write_small(dir("mixed"), "Head_ACCEL_x\tx\tACCEL\tHead\tg\n");
  EXPECT_NE(message(mixed).find("unlike the other channels of its type"), std::string::npos)
      << message(mixed);
  const fs::path no_rate = write_small(dir("rate"), "", false);
  EXPECT_NE(message(no_rate).find("_motion.json"), std::string::npos) << message(no_rate);
  const fs::path d = dir("nochannels");
  const fs::path lone = d / "sub-1_motion.tsv";
  std::ofstream(lone) << "1\t2\n";
  EXPECT_NE(message(lone).find("its channel list"), std::string::npos) << message(lone);
  EXPECT_FALSE(is_bids_motion((d / "x.tsv").string()));
}

TEST(BidsMotion, VendorNamesMapOntoSites) {
  EXPECT_EQ(site_from_vendor_name("LeftShank"), 2);
  EXPECT_EQ(site_from_vendor_name("left-lower-leg"), 2);
  EXPECT_EQ(site_from_vendor_name("RightForeArm"), 1);
  EXPECT_EQ(site_from_vendor_name("r_wrist"), 1);
  EXPECT_EQ(site_from_vendor_name("Sacrum"), kRootImu);
  EXPECT_EQ(site_from_vendor_name("HEAD"), 4);
  EXPECT_EQ(site_from_vendor_name("left-upper-leg"), -1);
  EXPECT_EQ(site_from_vendor_name("LeftFoot"), -1);
}

}  // namespace
}  // namespace psp::io
