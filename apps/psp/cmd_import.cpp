// psp import TABLE --map MAP.json | BIDS_MOTION.tsv | X-IMU3_FOLDER --out RAW.npz [--site S=N]
// [--force]: a vendor's CSV / TSV export, a BIDS-motion recording or an x-IMU3 folder (any rate,
// g or m/s^2, deg/s or rad/s) into a PSP raw recording at 60 Hz (docs/real-sensors.md, issue 15):
// the column map picks each sensor's columns, every channel is checked (broken or mislabelled data
// stops the import with a message naming the sensor and channel), units go to SI, orientations
// are fused with the ESKF when the file has none (9-axis with a magnetometer, else 6-axis), and
// the streams are resampled to 60 Hz. Then `psp calibrate` and `psp track` as for any raw file.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "io/bids_motion.h"
#include "io/column_map.h"
#include "io/imu_csv.h"
#include "io/imu_recording.h"
#include "io/output_path.h"
#include "io/sensor_streams.h"
#include "synth/eskf.h"

namespace psp::apps {

namespace {

struct ImportArgs {
  std::string table, map, out;
  std::vector<std::string> sites;
  bool force = false;
};

// units: what the data says (a still accelerometer reads ~1 g or ~9.81 m/s^2; the gyro turns like
// gravity does), else the map's word; a contradiction was reported by the checks
void settle_units(io::SensorStream& s, const io::ColumnMap& m, bool force, int& problems) {
  io::AccUnit acc = io::detect_acc_unit(s);
  if (acc == io::AccUnit::unknown) acc = m.acc_unit;
  io::GyroUnit gyro = s.gyro.empty() ? io::GyroUnit::unknown : io::detect_gyro_unit(s, acc);
  if (gyro == io::GyroUnit::unknown) gyro = m.gyro_unit;
  if (acc == io::AccUnit::unknown) {
    std::fprintf(stderr, "psp import: %s: acc: unit unknown; taken as m/s^2\n", s.name.c_str());
    ++problems;
    acc = io::AccUnit::m_s2;
  }
  if (gyro == io::GyroUnit::unknown && !s.gyro.empty()) {
    std::fprintf(
        stderr,
        "psp import: %s: gyro: the motion does not tell deg/s from rad/s; say gyro_unit in "
        "the map (taken as rad/s)\n",
        s.name.c_str());
    problems += !force;  // a still recording: not an error once forced
    gyro = io::GyroUnit::rad_s;
  }
  std::fprintf(stderr, "psp import: %s: acc in %s, gyro in %s\n", s.name.c_str(),
               io::unit_name(acc), s.gyro.empty() ? "-" : io::unit_name(gyro));
  io::to_si(s, acc, gyro);
}

io::ImuRecording to_recording(const std::array<std::optional<io::SensorStream>, kImus>& streams) {
  io::ImuRecording r;
  r.fps = 60;
  r.calibrated = false;
  size_t n = 0;
  for (const auto& s : streams)
    if (s) n = n ? std::min(n, s->t_s.size()) : s->t_s.size();
  const double nan = std::nan("");
  r.frames.resize(n);
  for (size_t t = 0; t < n; ++t)
    for (int i = 0; i < kImus; ++i) {
      ImuFrame& f = r.frames[t];
      const auto& s = streams[size_t(i)];
      f.R_mb[size_t(i)] = s ? s->q[t].toRotationMatrix() : Mat3::Constant(nan);  // R_IS (raw)
      f.acc_m[size_t(i)] = s ? s->acc[t] : Vec3::Constant(nan);
      f.gyro_m[size_t(i)] = s && !s->gyro.empty() ? s->gyro[t] : Vec3::Constant(nan);
    }
  return r;
}

// An x-IMU3 export: one folder per sensor named by body part (Inertial.csv, Magnetometer.csv,
// Quaternion.csv); the folders PSP has a site for (io::site_from_vendor_name) are read
std::array<std::optional<io::SensorStream>, kImus> read_ximu3_folders(
    const std::string& dir, io::ColumnMap& m, const std::map<int, std::string>& sites) {
  std::array<std::optional<io::SensorStream>, kImus> out;
  std::vector<std::filesystem::path> folders;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (std::filesystem::exists(e.path() / "Inertial.csv")) folders.push_back(e.path());
  std::sort(folders.begin(), folders.end());
  for (const auto& p : folders) {
    const std::string name = p.filename().string();
    int site = io::site_from_vendor_name(name);
    for (const auto& [s, n] : sites) {
      if (n == name)
        site = s;
      else if (s == site)
        site = -1;  // the site given to another folder
    }
    if (site < 0 || out[size_t(site)]) continue;
    out[size_t(site)] = io::ximu3_stream(io::read_ximu3(p.string()), name);
  }
  m.acc_unit = io::AccUnit::g, m.gyro_unit = io::GyroUnit::deg_s;  // x-IMU3's units (x-io docs)
  return out;
}

// --site left_lower_leg=LeftShank ...: site index -> the vendor's name
std::map<int, std::string> parse_sites(const std::vector<std::string>& opts) {
  std::map<int, std::string> out;
  for (const std::string& o : opts) {
    const size_t eq = o.find('=');
    int site = -1;
    for (int i = 0; i < kImus && eq != std::string::npos; ++i)
      if (o.substr(0, eq) == kImuNames[size_t(i)]) site = i;
    if (site < 0 || eq + 1 >= o.size())
      throw Error("--site " + o +
                  ": expected SITE=NAME with SITE one of left_forearm, right_forearm, "
                  "left_lower_leg, right_lower_leg, head, pelvis");
    out[site] = o.substr(eq + 1);
  }
  return out;
}

}  // namespace

void run_import(const ImportArgs& a) {
  std::vector<std::string> inputs = {a.table};
  if (!a.map.empty()) inputs.push_back(a.map);
  io::check_output(a.out, inputs, "--out", {".npz"});
  const std::map<int, std::string> sites = parse_sites(a.sites);
  const bool bids = a.map.empty() && io::is_bids_motion(a.table);
  const bool ximu3 = !bids && std::filesystem::is_directory(a.table);
  if (!ximu3 && !bids && a.map.empty())
    throw Error("--map MAP.json: required for a table (docs/real-sensors.md)");
  if (!sites.empty() && !a.map.empty())
    throw Error("--site: the column map names the sensors already (its \"sensors\")");
  io::ColumnMap m;
  std::array<std::optional<io::SensorStream>, kImus> streams;
  if (bids) {
    const io::BidsMotion b = io::read_bids_motion(a.table, sites);
    m = b.map;
    std::fprintf(stderr, "psp import: BIDS motion %s (%s)\n", b.motion_tsv.c_str(),
                 m.time_column.empty() ? fmt::format("{} Hz", m.rate_hz).c_str()
                                       : ("times from " + m.time_column).c_str());
    for (const std::string& p : b.ignored)
      std::fprintf(stderr, "psp import: tracked point %s: no PSP site, ignored\n", p.c_str());
    streams = io::read_bids_streams(b);
  } else if (ximu3) {
    streams = read_ximu3_folders(a.table, m, sites);
  } else {
    m = io::read_column_map(a.map);
    streams = io::read_mapped_table(a.table, m);
  }
  int problems = 0, sensors = 0;
  for (auto& s : streams) {
    if (!s) continue;
    ++sensors;
    io::StreamCheckParams cp;
    cp.declared_acc = m.acc_unit, cp.declared_gyro = m.gyro_unit;
    for (const io::StreamIssue& i : io::check_stream(*s, cp)) {
      std::fprintf(stderr, "psp import: %s\n", i.message().c_str());
      problems += i.fatal;
    }
  }
  if (sensors == 0)
    throw Error(!a.map.empty() ? a.map + ": sensors: the map names no PSP site"
                               : a.table +
                                     ": no sensor PSP has a site for (left-lower-leg, pelvis, "
                                     "...; or say which with --site SITE=NAME)");
  for (auto& s : streams)
    if (s) settle_units(*s, m, a.force, problems);
  if (problems > 0 && !a.force)
    throw Error(
        fmt::format("{}: {} problem(s) above; fix the data or the map, or --force to import anyway",
                    a.table, problems));
  double rate = 0, t0 = -1e300, t1 = 1e300;  // the span every sensor covers
  for (auto& s : streams)
    if (s) t0 = std::max(t0, s->t_s.front()), t1 = std::min(t1, s->t_s.back());
  if (!(t1 > t0)) throw Error(a.table + ": the sensors' recordings do not overlap in time");
  for (auto& s : streams) {
    if (!s) continue;
    rate = io::median_rate(*s);
    if (s->q.empty()) {
      const int axes = synth::fuse_orientations(synth::EskfParams{}, *s);
      std::fprintf(stderr,
                   "psp import: %s: no orientation in the file: %d-axis ESKF (acc + gyro%s)\n",
                   s->name.c_str(), axes, axes == 9 ? " + mag" : "");
    }
    s = io::resample_stream(*s, 60, t0, t1);
  }
  const io::ImuRecording rec = to_recording(streams);
  io::write_imu_recording_npz(a.out, rec);
  std::printf("wrote %s: %zu frames (%.1f s) at 60 Hz from %.0f Hz, %d of 6 sensors", a.out.c_str(),
              rec.frames.size(), double(rec.frames.size()) / 60, rate, sensors);
  for (int i = 0; i < kImus; ++i)
    if (!streams[size_t(i)]) std::printf("%s missing %s", i ? "," : ";", kImuNames[size_t(i)]);
  std::printf("\nraw sensors: run psp calibrate %s, then psp track with --calibration\n",
              a.out.c_str());
}

void add_import(CLI::App& app) {
  auto a = std::make_shared<ImportArgs>();
  CLI::App* cmd =
      app.add_subcommand("import",
                         "a vendor's CSV / TSV, BIDS motion or x-IMU3 export into a PSP raw "
                         "recording (60 Hz)");
  cmd->add_option("table", a->table,
                  "the CSV / TSV file (with --map), a BIDS *_motion.tsv (or its folder), or an "
                  "x-IMU3 export folder")
      ->required();
  cmd->add_option("--map", a->map,
                  "the column map (JSON; docs/real-sensors.md); not for BIDS or x-IMU3");
  cmd->add_option("--site", a->sites,
                  "SITE=NAME: the vendor's sensor (BIDS tracked_point, x-IMU3 folder) on a PSP "
                  "site, where its name does not say it (e.g. left_lower_leg=LLeg)");
  cmd->add_option("--out", a->out, "the raw recording to write (.npz)")->required();
  cmd->add_flag("--force", a->force, "import even after the checks found problems");
  cmd->callback([a] { run_import(*a); });
}

}  // namespace psp::apps
