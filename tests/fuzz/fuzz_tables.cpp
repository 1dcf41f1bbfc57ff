// Vendor tables (issue 15's importers): an x-IMU3 sensor folder (the input as each of its three
// CSV files) and a CSV / TSV read through a fixed column map, then the stream checks and the
// resampling on what was read. The first byte chooses.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "core/error.h"
#include "fuzz_common.h"
#include "io/column_map.h"
#include "io/imu_csv.h"
#include "io/sensor_streams.h"

namespace {

void exercise(psp::io::SensorStream s) {
  psp::io::check_stream(s);
  psp::io::to_si(s, psp::io::detect_acc_unit(s), psp::io::GyroUnit::rad_s);
  if (s.t_s.size() < 20000) psp::io::resample_stream(s, 60);  // bounded work per input
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t* p = data + 1;
  const std::size_t n = size - 1;
  try {
    if (data[0] % 2 == 0) {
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
