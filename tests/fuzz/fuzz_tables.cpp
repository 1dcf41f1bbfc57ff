// Vendor tables (issue 15's importers): an x-IMU3 sensor folder (the input as each of its three
// CSV files), a CSV / TSV read through a fixed column map, and a BIDS-motion recording (the input
// as its channel list, or as its motion.tsv beside a fixed channel list), then the stream checks
// and the resampling on what was read. The first byte chooses.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "core/error.h"
#include "fuzz_common.h"
#include "io/bids_motion.h"
#include "io/column_map.h"
#include "io/imu_csv.h"
#include "io/sensor_streams.h"

namespace {

void exercise(psp::io::SensorStream s) {
  psp::io::check_stream(s);
  psp::io::to_si(s, psp::io::detect_acc_unit(s), psp::io::GyroUnit::rad_s);
  if (s.t_s.size() < 20000) psp::io::resample_stream(s, 60);  // bounded work per input
}

void write(const std::string& path, const std::uint8_t* p, std::size_t n) {
  if (std::FILE* out = std::fopen(path.c_str(), "wb")) {
    if (n) std::fwrite(p, 1, n, out);
    std::fclose(out);
  }
}

// a BIDS recording with the input as its channel list (channels) or as its motion.tsv
void bids(const std::uint8_t* p, std::size_t n, bool channels) {
  const std::string dir = "/tmp/psp-fuzz-bids-" + std::to_string(getpid());
  ::mkdir(dir.c_str(), 0755);
  const std::string stem = dir + "/sub-1_task-x_tracksys-imu";
  const std::string list =
      "name\tcomponent\ttype\ttracked_point\tunits\nax\tx\tACCEL\tLeftShank\tg\n"
      "ay\ty\tACCEL\tLeftShank\tg\naz\tz\tACCEL\tLeftShank\tg\n"
      "gx\tx\tGYRO\tLeftShank\tdeg/s\ngy\ty\tGYRO\tLeftShank\tdeg/s\n"
      "gz\tz\tGYRO\tLeftShank\tdeg/s\n";
  const std::string motion = "0\t1\t0\t0.1\t0.2\t0.3\n0\t1.01\t0\t0.1\t0.2\t0.3\n";
  if (channels)
    write(stem + "_channels.tsv", p, n);
  else
    write(stem + "_channels.tsv", reinterpret_cast<const std::uint8_t*>(list.data()), list.size());
  if (channels)
    write(stem + "_motion.tsv", reinterpret_cast<const std::uint8_t*>(motion.data()),
          motion.size());
  else
    write(stem + "_motion.tsv", p, n);
  const std::string json = R"({"SamplingFrequency": 100})";
  write(stem + "_motion.json", reinterpret_cast<const std::uint8_t*>(json.data()), json.size());
  const psp::io::BidsMotion b = psp::io::read_bids_motion(stem + "_motion.tsv");
  for (const auto& s : psp::io::read_bids_streams(b))
    if (s) exercise(*s);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t* p = data + 1;
  const std::size_t n = size - 1;
  try {
    if (data[0] % 4 >= 2) {
      bids(p, n, data[0] % 4 == 2);
    } else if (data[0] % 4 == 0) {
      const std::string dir = "/tmp/psp-fuzz-ximu3-" + std::to_string(getpid());
      ::mkdir(dir.c_str(), 0755);
      for (const char* f : {"/Inertial.csv", "/Magnetometer.csv", "/Quaternion.csv"}) {
        std::FILE* out = std::fopen((dir + f).c_str(), "wb");
        if (!out) return 0;
        if (n) std::fwrite(p, 1, n, out);
        std::fclose(out);
      }
      exercise(psp::io::ximu3_stream(psp::io::read_ximu3(dir), "fuzz"));
    } else {
      psp::io::ColumnMap m;
      m.time_column = "t";
      psp::io::SensorColumns c;
      c.vendor_name = "s";
      c.acc = {"ax", "ay", "az"}, c.gyro = {"gx", "gy", "gz"}, c.quat = {"qw", "qx", "qy", "qz"};
      m.sensors[5] = c;
      const auto streams = psp::io::read_mapped_table(psp::fuzz::temp_file(p, n, ".csv"), m);
      if (streams[5]) exercise(*streams[5]);
    }
  } catch (const psp::Error&) {
  }
  return 0;
}
