#include "io/imu_csv.h"

#include <fmt/format.h>

#include <algorithm>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::io {

namespace {

// rows of n numbers after a header line
std::vector<std::vector<double>> read_numeric_csv(const std::string& path, size_t n) {
  const TextFile f = TextFile::load(path);
  std::vector<std::vector<double>> rows;
  for (int i = 1; i < f.n_lines(); ++i) {
    const std::string_view line = f.line(i);
    if (line.empty()) continue;
    std::vector<double> r;
    size_t start = 0;
    while (start <= line.size()) {
      size_t c = line.find(',', start);
      if (c == std::string_view::npos) c = line.size();
      double v = 0;
      if (!parse_double(line.substr(start, c - start), v))
        throw ParseError(path, i + 1, fmt::format("column {}", r.size() + 1),
                         "expected a number, got " + printable(line.substr(start, c - start)));
      r.push_back(v);
      start = c + 1;
    }
    if (r.size() != n)
      throw ParseError(path, i + 1, "", fmt::format("{} columns, expected {}", r.size(), n));
    if (!rows.empty() && r[0] <= rows.back()[0])
      throw ParseError(path, i + 1, "Timestamp", "timestamps must increase");
    rows.push_back(std::move(r));
  }
  if (rows.empty()) throw ParseError(path, 0, "", "no samples");
  return rows;
}

}  // namespace

XImu3Recording read_ximu3(const std::string& dir) {
  XImu3Recording r;
  r.dir = dir;
  for (const auto& row : read_numeric_csv(dir + "/Inertial.csv", 7))
    r.inertial.push_back(
        {row[0] * 1e-6, Vec3(row[1], row[2], row[3]), Vec3(row[4], row[5], row[6])});
  for (const auto& row : read_numeric_csv(dir + "/Magnetometer.csv", 4)) {
    r.mag_t.push_back(row[0] * 1e-6);
    r.mag.emplace_back(row[1], row[2], row[3]);
  }
  for (const auto& row : read_numeric_csv(dir + "/Quaternion.csv", 5)) {
    r.quat_t.push_back(row[0] * 1e-6);
    r.quat.push_back(Quat(row[1], row[2], row[3], row[4]).normalized());
  }
  return r;
}

SensorStream ximu3_stream(const XImu3Recording& r, const std::string& name) {
  SensorStream s;
  s.name = name;
  for (const ImuSample& x : r.inertial) {
    s.t_s.push_back(x.t);
    s.acc.push_back(x.acc_g);
    s.gyro.push_back(x.gyro_dps);
  }
  // index of the last sample at or before t in times (0 if none), and the fraction to the next
  auto locate = [](const std::vector<double>& times, double t, size_t& i) {
    i = size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin());
    i = i == 0 ? 0 : i - 1;
    if (i + 1 >= times.size()) return 0.0;
    return std::clamp((t - times[i]) / (times[i + 1] - times[i]), 0.0, 1.0);
  };
  if (r.mag.size() >= 2)
    for (double t : s.t_s) {
      size_t i;
      const double u = locate(r.mag_t, t, i);
      s.mag.push_back(i + 1 < r.mag.size() ? Vec3((1 - u) * r.mag[i] + u * r.mag[i + 1])
                                           : r.mag[i]);
    }
  if (r.quat.size() >= 2)
    for (double t : s.t_s) {
      size_t i;
      const double u = locate(r.quat_t, t, i);
      s.q.push_back(i + 1 < r.quat.size() ? r.quat[i].slerp(u, r.quat[i + 1]) : r.quat[i]);
    }
  return s;
}

}  // namespace psp::io
