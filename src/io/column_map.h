// A vendor's CSV / TSV export read through a column map (issue 15): a JSON file that says which
// column is which sensor's acc / gyro / mag / quaternion, the units, and the time column or the
// rate. Sensors are named by PSP site (left_forearm ... pelvis); vendor sensors the map does not
// name are ignored. Example (docs/real-sensors.md):
//   {"delimiter": "auto", "time": {"column": "t", "unit": "ms"}, "acc_unit": "g",
//    "gyro_unit": "deg/s",
//    "sensors": {"left_lower_leg": {"name": "leftShank", "acc": ["ax_L", "ay_L", "az_L"],
//                                   "gyro": ["gx_L", "gy_L", "gz_L"]}}}
// "rate_hz": N instead of "time" when the file has no time column. Empty cells and NaN are NaN.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/imu_frame.h"
#include "io/sensor_streams.h"

namespace psp::io {

struct SensorColumns {
  std::string vendor_name;  // for messages ("leftShank"); the site name if the map gives none
  std::vector<std::string> acc, gyro, mag, quat;  // 3, 3, 3 and 4 (w x y z) column names, or empty
};

struct ColumnMap {
  char delimiter = 0;       // 0: detect (tab, comma or semicolon, from the header)
  std::string time_column;  // empty: rate_hz
  double time_scale = 1;    // to seconds (ms 1e-3, us 1e-6, ns 1e-9)
  double rate_hz = 0;
  AccUnit acc_unit = AccUnit::unknown;                      // unknown: detect
  GyroUnit gyro_unit = GyroUnit::unknown;                   // unknown: detect
  std::array<std::optional<SensorColumns>, kImus> sensors;  // by PSP site
};

/// The PSP site a vendor's sensor name stands for (-1: none), by common names, case and
/// punctuation ignored: LeftShank / left_lower_leg / LeftLowerLeg -> left_lower_leg,
/// RightForeArm / right-lower-arm / RightWrist -> right_forearm, Sacrum / LowerBack / Pelvis ->
/// pelvis, Head / Forehead -> head.
int site_from_vendor_name(std::string_view name);

/// Reads a column map; psp::Error naming the file and the field.
ColumnMap read_column_map(const std::string& json_path);

/// The six sites' streams (a site the map does not name: nullopt). Units as in the file (to_si
/// converts). psp::ParseError naming the file, line and column for a bad cell or a missing
/// column.
std::array<std::optional<SensorStream>, kImus> read_mapped_table(const std::string& table_path,
                                                                 const ColumnMap& map);
/// The same for a file without a header line (BIDS motion): `column_names` names its columns in
/// order (a header line that is there anyway is checked against their count and skipped).
std::array<std::optional<SensorStream>, kImus> read_mapped_table(
    const std::string& table_path, const ColumnMap& map,
    const std::vector<std::string>& column_names);

}  // namespace psp::io
