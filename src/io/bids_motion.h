// The BIDS-motion layout (BIDS 1.9, "Motion"; issue 15): a recording is three files beside each
// other, sub-<s>_task-<t>_tracksys-<k>_motion.tsv (one column per channel, no header line),
// ..._channels.tsv (one row per column: name, component, type, tracked_point, units) and
// ..._motion.json (SamplingFrequency). IMU channels have type ACCEL / GYRO / MAGN (component x, y,
// z) or ORNT (quat_x, quat_y, quat_z, quat_w); a LATENCY channel, if any, gives the sample times.
// Tracked points are put on PSP's six sites by name (io::site_from_vendor_name, e.g. LeftShank ->
// left_lower_leg) or by the caller's overrides; the other tracked points are ignored.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "io/column_map.h"

namespace psp::io {

struct BidsMotion {
  std::string motion_tsv, channels_tsv, motion_json;
  std::vector<std::string> columns;  // channel names, in the motion.tsv's column order
  ColumnMap map;                     // the sites' channels, units, LATENCY column or rate
  std::vector<std::string> ignored;  // tracked points without a PSP site
};

/// True for a `*_motion.tsv` path, or a folder holding exactly one.
bool is_bids_motion(const std::string& path);

/// Reads the channel list and the sidecar of a `*_motion.tsv` (or a folder with one) and maps the
/// tracked points onto the sites (`sites`: site index -> tracked_point, overriding the names).
/// psp::Error / ParseError naming the file, line and field.
BidsMotion read_bids_motion(const std::string& path, const std::map<int, std::string>& sites = {});

/// The six sites' streams of a BIDS recording (read_mapped_table on its motion.tsv).
std::array<std::optional<SensorStream>, kImus> read_bids_streams(const BidsMotion& b);

}  // namespace psp::io
