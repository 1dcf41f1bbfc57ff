#include "io/bids_motion.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::io {

namespace fs = std::filesystem;

namespace {

constexpr const char* kSuffix = "_motion.tsv";

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

std::string find_motion_tsv(const std::string& path) {
  if (!fs::is_directory(path)) return ends_with(path, kSuffix) ? path : "";
  std::string found;
  for (const auto& e : fs::directory_iterator(path)) {
    const std::string p = e.path().string();
    if (!ends_with(p, kSuffix)) continue;
    if (!found.empty()) return "";  // ambiguous: the caller names the file
    found = p;
  }
  return found;
}

std::vector<std::string> tab_cells(std::string_view line) {
  std::vector<std::string> out;
  size_t a = 0;
  for (size_t b = 0; b <= line.size(); ++b)
    if (b == line.size() || line[b] == '\t') {
      std::string c(line.substr(a, b - a));
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      out.push_back(c);
      a = b + 1;
    }
  return out;
}

struct Channel {
  std::string name, component, type, point, units;
  int line = 0;
};

std::vector<Channel> read_channels(const std::string& path) {
  const TextFile f = TextFile::load(path);
  if (f.n_lines() < 2)
    throw ParseError(path, 1, "header", "a header line and channel rows expected");
  const auto head = tab_cells(f.line(0));
  auto col = [&](const char* n) {
    for (size_t i = 0; i < head.size(); ++i)
      if (to_lower(head[i]) == n) return int(i);
    throw ParseError(path, 1, n, "required column missing (BIDS motion channels.tsv)");
  };
  const int c_name = col("name"), c_comp = col("component"), c_type = col("type"),
            c_point = col("tracked_point"), c_units = col("units");
  std::vector<Channel> out;
  for (int ln = 1; ln < f.n_lines(); ++ln) {
    if (f.line(ln).empty()) continue;
    const auto cells = tab_cells(f.line(ln));
    if (cells.size() != head.size())
      throw ParseError(
          path, ln + 1, "row",
          std::to_string(cells.size()) + " cells, the header has " + std::to_string(head.size()));
    out.push_back({cells[size_t(c_name)], to_lower(cells[size_t(c_comp)]),
                   to_lower(cells[size_t(c_type)]), cells[size_t(c_point)],
                   to_lower(cells[size_t(c_units)]), ln + 1});
  }
  return out;
}

// one unit for each kind over the file: the checks and unit detection work per sensor, but the
// column map has one word per kind
template <typename U>
void settle(U& unit, U u, const Channel& c, const std::string& path) {
  if (unit != U::unknown && u != unit)
    throw ParseError(path, c.line, "units",
                     "channel " + c.name + " has unit '" + c.units +
                         "' unlike the other channels of its type (one unit per type)");
  unit = u;
}

void add_unit(ColumnMap& m, const Channel& c, const std::string& path) {
  if (c.units == "n/a" || (c.type != "accel" && c.type != "gyro")) return;
  AccUnit acc;
  GyroUnit gyro;
  if (c.type == "accel" && parse_unit(c.units, &acc)) return settle(m.acc_unit, acc, c, path);
  if (c.type == "gyro" && parse_unit(c.units, &gyro)) return settle(m.gyro_unit, gyro, c, path);
  throw ParseError(
      path, c.line, "units",
      (c.type == "accel" ? "ACCEL channel " : "GYRO channel ") + c.name + ": unit '" + c.units +
          (c.type == "accel" ? "' (m/s^2 or g expected)" : "' (rad/s or deg/s expected)"));
}

void read_sidecar(const std::string& path, ColumnMap& m) {
  if (!m.time_column.empty() && !fs::exists(path)) return;  // LATENCY gives the times
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(TextFile::load(path).content());
    if (m.time_column.empty()) m.rate_hz = j.at("SamplingFrequency").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": SamplingFrequency: " + e.what());
  }
  if (m.time_column.empty() && !(m.rate_hz >= 1 && m.rate_hz <= 2000))
    throw Error(path + ": SamplingFrequency: " + std::to_string(m.rate_hz) +
                " Hz (1..2000 expected; or a LATENCY channel)");
}

}  // namespace

bool is_bids_motion(const std::string& path) { return !find_motion_tsv(path).empty(); }

BidsMotion read_bids_motion(const std::string& path, const std::map<int, std::string>& sites) {
  BidsMotion b;
  b.motion_tsv = find_motion_tsv(path);
  if (b.motion_tsv.empty())
    throw Error(path + ": not a BIDS motion file (*_motion.tsv, or a folder with exactly one)");
  const std::string stem =
      b.motion_tsv.substr(0, b.motion_tsv.size() - std::string(kSuffix).size());
  b.channels_tsv = stem + "_channels.tsv", b.motion_json = stem + "_motion.json";
  if (!fs::exists(b.channels_tsv))
    throw Error(b.motion_tsv + ": its channel list " + b.channels_tsv + " is missing");
  const std::vector<Channel> ch = read_channels(b.channels_tsv);
  ColumnMap& m = b.map;
  m.delimiter = '\t';
  std::map<std::string, int> site_of;  // tracked point -> site
  for (const auto& [site, point] : sites) site_of[point] = site;
  for (const Channel& c : ch) {
    b.columns.push_back(c.name);
    if (c.type == "latency" && m.time_column.empty()) {
      m.time_column = c.name;
      m.time_scale = c.units == "ms" ? 1e-3 : 1;
    }
    if (c.type != "accel" && c.type != "gyro" && c.type != "magn" && c.type != "ornt") continue;
    int site = -1;
    if (site_of.count(c.point)) {
      site = site_of.at(c.point);
    } else {
      bool taken = false;  // a site given by override is not matched by name again
      const int s = site_from_vendor_name(c.point);
      for (const auto& kv : sites) taken |= kv.first == s;
      site = taken ? -1 : s;
    }
    if (site < 0) {
      if (std::find(b.ignored.begin(), b.ignored.end(), c.point) == b.ignored.end())
        b.ignored.push_back(c.point);
      continue;
    }
    auto& sc = m.sensors[size_t(site)];
    if (!sc) sc = SensorColumns{c.point, {}, {}, {}, {}};
    if (sc->vendor_name != c.point)
      throw ParseError(b.channels_tsv, c.line, "tracked_point",
                       "both " + sc->vendor_name + " and " + c.point + " map to the site " +
                           kImuNames[size_t(site)] + " (say which with --site)");
    static const char* kAxes[] = {"x", "y", "z"};
    static const char* kQuat[] = {"quat_w", "quat_x", "quat_y", "quat_z"};  // PSP's w x y z
    const bool quat = c.type == "ornt";
    std::vector<std::string>& v = c.type == "accel"  ? sc->acc
                                  : c.type == "gyro" ? sc->gyro
                                  : c.type == "magn" ? sc->mag
                                                     : sc->quat;
    v.resize(quat ? 4 : 3);
    int k = -1;
    for (int a = 0; a < (quat ? 4 : 3); ++a)
      if (c.component == (quat ? kQuat[a] : kAxes[a])) k = a;
    if (k < 0)
      throw ParseError(b.channels_tsv, c.line, "component",
                       "'" + c.component + "' (type " + c.type +
                           (quat ? ": quat_x, quat_y, quat_z or quat_w)" : ": x, y or z)"));
    v[size_t(k)] = c.name;
    add_unit(m, c, b.channels_tsv);
  }
  for (int i = 0; i < kImus; ++i) {
    auto& sc = m.sensors[size_t(i)];
    if (!sc) continue;
    auto complete = [](const std::vector<std::string>& v) {
      for (const auto& n : v)
        if (n.empty()) return false;
      return true;
    };
    const std::string where = b.channels_tsv + ": tracked_point " + sc->vendor_name;
    if (sc->acc.empty() || !complete(sc->acc)) throw Error(where + ": ACCEL x, y and z required");
    if (!complete(sc->gyro) || !complete(sc->mag) || !complete(sc->quat))
      throw Error(where + ": a GYRO, MAGN or ORNT channel lacks a component");
    if (sc->gyro.empty() && sc->quat.empty())
      throw Error(where + ": needs GYRO channels (for the orientation filter) or ORNT");
  }
  read_sidecar(b.motion_json, m);
  return b;
}

std::array<std::optional<SensorStream>, kImus> read_bids_streams(const BidsMotion& b) {
  return read_mapped_table(b.motion_tsv, b.map, b.columns);
}

}  // namespace psp::io
