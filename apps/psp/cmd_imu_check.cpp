// psp imu-check: the orientation filter on the real x-IMU3 recording against the sensors' own AHRS.
#include <filesystem>
#include <memory>

#include "apps/psp/commands.h"
#include "io/data_dir.h"
#include "synth/orientation_check.h"

namespace psp::apps {

void add_imu_check(CLI::App& app) {
  auto data = std::make_shared<std::string>();
  auto warmup = std::make_shared<double>(2.0);
  CLI::App* cmd = app.add_subcommand(
      "imu-check", "run the ESKF on the real x-IMU3 recording and compare with the vendor AHRS");
  cmd->add_option("--data", *data, "data folder (default $PSP_DATA_DIR or ../shared/data)");
  cmd->add_option("--warmup", *warmup, "seconds ignored at the start")->capture_default_str();
  cmd->callback([data, warmup] {
    namespace fs = std::filesystem;
    const fs::path root =
        fs::path(io::resolve_data_dir(*data)) / "imu-real" / "xio-x-imu3-lower-body";
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(root))
      if (e.is_directory()) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    std::printf(
        "| sensor | samples | mean (deg) | p95 (deg) | max (deg) | acc updates | mag updates "
        "|\n|---|---|---|---|---|---|---|\n");
    double all = 0;
    int n = 0;
    for (const auto& d : dirs) {
      const synth::VendorComparison c =
          synth::compare_with_vendor(io::read_ximu3(d.string()), {}, *warmup);
      std::printf("| %s | %d | %.2f | %.2f | %.2f | %ld | %ld |\n", d.filename().c_str(), c.samples,
                  c.mean_deg, c.p95_deg, c.max_deg, c.acc_updates, c.mag_updates);
      all += c.mean_deg * c.samples;
      n += c.samples;
    }
    std::printf("\nmean over all sensors: %.2f deg\n", n ? all / n : 0.0);
  });
}

}  // namespace psp::apps
