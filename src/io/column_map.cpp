#include "io/column_map.h"

#include <cctype>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::io {

namespace {

std::vector<std::string> names(const nlohmann::json& s, const char* key, size_t n,
                               const std::string& where) {
  if (!s.contains(key)) return {};
  const auto& v = s.at(key);
  if (!v.is_array() || v.size() != n)
    throw Error(where + "." + key + ": " + std::to_string(n) + " column names expected");
  std::vector<std::string> out;
  for (const auto& x : v) {
    if (!x.is_string()) throw Error(where + "." + key + ": column names are strings");
    out.push_back(x.get<std::string>());
  }
  return out;
}

int site_index(const std::string& name, const std::string& where) {
  for (int i = 0; i < kImus; ++i)
    if (name == kImuNames[size_t(i)]) return i;
  throw Error(where + ": '" + name +
              "' is not a PSP sensor site (left_forearm, right_forearm, left_lower_leg, "
              "right_lower_leg, head, pelvis)");
}

std::vector<std::string_view> split(std::string_view line, char d) {
  std::vector<std::string_view> out;
  size_t a = 0;
  for (size_t b = 0; b <= line.size(); ++b)
    if (b == line.size() || line[b] == d) {
      std::string_view cell = line.substr(a, b - a);
      while (!cell.empty() && (cell.front() == ' ' || cell.front() == '"')) cell.remove_prefix(1);
      while (!cell.empty() && (cell.back() == ' ' || cell.back() == '"' || cell.back() == '\r'))
        cell.remove_suffix(1);
      out.push_back(cell);
      a = b + 1;
    }
  return out;
}

}  // namespace

int site_from_vendor_name(std::string_view name) {
  std::string n;
  for (char c : name)
    if (std::isalnum(static_cast<unsigned char>(c))) n += char(std::tolower(c));
  static const char* kLimb[] = {"forearm", "lowerarm", "wrist", "lowerleg",
                                "shank",   "shin",     "ankle"};
  for (const std::string side : {"left", "right"}) {
    const std::string s1(1, side[0]);
    for (int k = 0; k < 7; ++k) {
      const std::string limb = kLimb[k];
      if (n == side + limb || n == s1 + limb || n == limb + side || n == limb + s1)
        return (k < 3 ? 0 : 2) + (side == "right");
    }
  }
  for (const char* h : {"head", "forehead", "headband"})
    if (n == h) return 4;
  for (const char* p : {"pelvis", "sacrum", "lowerback", "lumbar", "waist", "hips", "root"})
    if (n == p) return kRootImu;
  return -1;
}

ColumnMap read_column_map(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(TextFile::load(path).content());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
  ColumnMap m;
  std::string field = "delimiter";
  try {
    const std::string d = j.value("delimiter", std::string("auto"));
    if (d == "\\t" || d == "tab")
      m.delimiter = '\t';
    else if (d.size() == 1)
      m.delimiter = d[0];
    else if (d != "auto")
      throw Error(path + ": delimiter: one character, \"tab\" or \"auto\"");
    field = "time";
    if (j.contains("time")) {
      m.time_column = j.at("time").at("column").get<std::string>();
      const std::string u = j.at("time").value("unit", std::string("s"));
      const std::map<std::string, double> scale = {
          {"s", 1}, {"ms", 1e-3}, {"us", 1e-6}, {"ns", 1e-9}};
      if (!scale.count(u)) throw Error(path + ": time.unit: s, ms, us or ns, got '" + u + "'");
      m.time_scale = scale.at(u);
    }
    field = "rate_hz";
    m.rate_hz = j.value("rate_hz", 0.0);
    if (m.time_column.empty() && !(m.rate_hz >= 1 && m.rate_hz <= 2000))
      throw Error(path + ": needs \"time\": {\"column\": ...} or \"rate_hz\" within 1..2000");
    field = "acc_unit";
    const std::string au = j.value("acc_unit", std::string("auto"));
    if (au != "auto" && !parse_unit(au, &m.acc_unit))
      throw Error(path + ": acc_unit: g, m/s^2 or auto, got '" + au + "'");
    field = "gyro_unit";
    const std::string gu = j.value("gyro_unit", std::string("auto"));
    if (gu != "auto" && !parse_unit(gu, &m.gyro_unit))
      throw Error(path + ": gyro_unit: deg/s, rad/s or auto, got '" + gu + "'");
    field = "sensors";
    for (const auto& [site, s] : j.at("sensors").items()) {
      const std::string where = path + ": sensors." + site;
      SensorColumns c;
      c.vendor_name = s.value("name", site);
      c.acc = names(s, "acc", 3, where), c.gyro = names(s, "gyro", 3, where);
      c.mag = names(s, "mag", 3, where), c.quat = names(s, "quat", 4, where);
      if (c.acc.empty()) throw Error(where + ".acc: required (3 column names)");
      if (c.gyro.empty() && c.quat.empty())
        throw Error(where + ": needs gyro columns (for the orientation filter) or quat columns");
      m.sensors[size_t(site_index(site, where))] = c;
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + field + ": " + e.what());
  }
  return m;
}

std::array<std::optional<SensorStream>, kImus> read_mapped_table(const std::string& path,
                                                                 const ColumnMap& m) {
  return read_mapped_table(path, m, {});
}

std::array<std::optional<SensorStream>, kImus> read_mapped_table(
    const std::string& path, const ColumnMap& m, const std::vector<std::string>& column_names) {
  const TextFile f = TextFile::load(path);
  const bool headless = !column_names.empty();
  if (f.n_lines() < (headless ? 1 : 2))
    throw ParseError(path, 1, "header", "a header line and data lines expected");
  const std::string_view header = f.line(0);
  char d = m.delimiter;
  if (!d)
    d = header.find('\t') != std::string_view::npos  ? '\t'
        : header.find(';') != std::string_view::npos ? ';'
                                                     : ',';
  std::vector<std::string_view> head =
      headless ? std::vector<std::string_view>(column_names.begin(), column_names.end())
               : split(header, d);
  int first = headless ? 0 : 1;
  if (headless) {  // a header line anyway (BIDS says none): it must name the same columns
    const auto cells = split(header, d);
    double v;
    if (!cells.empty() && !parse_double(cells[0], v) && to_lower(cells[0]) != "nan" &&
        to_lower(cells[0]) != "n/a") {
      if (cells.size() != head.size())
        throw ParseError(path, 1, "header",
                         std::to_string(cells.size()) + " columns, the channel list names " +
                             std::to_string(head.size()));
      first = 1;
    }
  }
  auto column = [&](const std::string& name) {
    for (size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return int(i);
    throw ParseError(path, 1, name, "no such column in the header (the column map names it)");
  };
  const int t_col = m.time_column.empty() ? -1 : column(m.time_column);
  struct Cols {
    std::vector<int> acc, gyro, mag, quat;
  };
  std::array<std::optional<Cols>, kImus> cols;
  std::array<std::optional<SensorStream>, kImus> out;
  for (int i = 0; i < kImus; ++i) {
    if (!m.sensors[size_t(i)]) continue;
    const SensorColumns& c = *m.sensors[size_t(i)];
    Cols k;
    for (const auto& n : c.acc) k.acc.push_back(column(n));
    for (const auto& n : c.gyro) k.gyro.push_back(column(n));
    for (const auto& n : c.mag) k.mag.push_back(column(n));
    for (const auto& n : c.quat) k.quat.push_back(column(n));
    cols[size_t(i)] = k;
    out[size_t(i)] = SensorStream{};
    out[size_t(i)]->name = c.vendor_name;
  }
  for (int ln = first; ln < f.n_lines(); ++ln) {
    const std::string_view line = f.line(ln);
    if (line.empty() || line == "\r") continue;
    const auto cells = split(line, d);
    auto value = [&](int col) {
      if (col >= int(cells.size()))
        throw ParseError(path, ln + 1, std::string(head[size_t(col)]),
                         "the line has " + std::to_string(cells.size()) + " cells");
      const std::string_view c = cells[size_t(col)];
      if (c.empty() || to_lower(c) == "nan" || to_lower(c) == "n/a") return std::nan("");
      double v;
      if (!parse_double(c, v))
        throw ParseError(path, ln + 1, std::string(head[size_t(col)]),
                         "not a number: '" + printable(c) + "'");
      return v;
    };
    const double t = t_col >= 0 ? value(t_col) * m.time_scale : double(ln - first) / m.rate_hz;
    if (!std::isfinite(t)) throw ParseError(path, ln + 1, m.time_column, "no time");
    auto vec = [&](const std::vector<int>& k) {
      return Vec3(value(k[0]), value(k[1]), value(k[2]));
    };
    for (int i = 0; i < kImus; ++i) {
      if (!cols[size_t(i)]) continue;
      const Cols& k = *cols[size_t(i)];
      SensorStream& s = *out[size_t(i)];
      s.t_s.push_back(t);
      s.acc.push_back(vec(k.acc));
      if (!k.gyro.empty()) s.gyro.push_back(vec(k.gyro));
      if (!k.mag.empty()) s.mag.push_back(vec(k.mag));
      if (!k.quat.empty()) {
        Quat q(value(k.quat[0]), value(k.quat[1]), value(k.quat[2]), value(k.quat[3]));
        if (!(std::abs(q.norm() - 1) < 0.05))
          throw ParseError(path, ln + 1, std::string(head[size_t(k.quat[0])]),
                           "quaternion norm " + std::to_string(q.norm()) + ", not 1");
        s.q.push_back(q.normalized());
      }
    }
  }
  return out;
}

}  // namespace psp::io
