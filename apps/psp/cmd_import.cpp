// psp import TABLE --map MAP.json --out RAW.npz [--force]: a vendor's CSV / TSV export (any rate,
// g or m/s^2, deg/s or rad/s) into a PSP raw recording at 60 Hz (docs/real-sensors.md, issue 15):
// the column map picks each sensor's columns, every channel is checked (broken or mislabelled data
// stops the import with a message naming the sensor and channel), units go to SI, orientations
// are fused with the ESKF when the file has none (9-axis with a magnetometer, else 6-axis), and
// the streams are resampled to 60 Hz. Then `psp calibrate` and `psp track` as for any raw file.
#include <fmt/format.h>

#include <cmath>
#include <memory>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "io/column_map.h"
#include "io/imu_recording.h"
#include "io/output_path.h"
#include "io/sensor_streams.h"
#include "synth/eskf.h"

namespace psp::apps {

namespace {

struct ImportArgs {
  std::string table, map, out;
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

}  // namespace

void run_import(const ImportArgs& a) {
  io::check_output(a.out, {a.table, a.map}, "--out", {".npz"});
  const io::ColumnMap m = io::read_column_map(a.map);
  auto streams = io::read_mapped_table(a.table, m);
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
  if (sensors == 0) throw Error(a.map + ": sensors: the map names no PSP site");
  for (auto& s : streams)
    if (s) settle_units(*s, m, a.force, problems);
  if (problems > 0 && !a.force)
    throw Error(
        fmt::format("{}: {} problem(s) above; fix the data or the map, or --force to import anyway",
                    a.table, problems));
  double rate = 0;
  for (auto& s : streams) {
    if (!s) continue;
    rate = io::median_rate(*s);
    if (s->q.empty()) {
      const int axes = synth::fuse_orientations(synth::EskfParams{}, *s);
      std::fprintf(stderr,
                   "psp import: %s: no orientation in the file: %d-axis ESKF (acc + gyro%s)\n",
                   s->name.c_str(), axes, axes == 9 ? " + mag" : "");
    }
    s = io::resample_stream(*s, 60);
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
      app.add_subcommand("import", "a vendor's CSV / TSV export into a PSP raw recording (60 Hz)");
  cmd->add_option("table", a->table, "the CSV / TSV file")->required();
  cmd->add_option("--map", a->map, "the column map (JSON; docs/real-sensors.md)")->required();
  cmd->add_option("--out", a->out, "the raw recording to write (.npz)")->required();
  cmd->add_flag("--force", a->force, "import even after the checks found problems");
  cmd->callback([a] { run_import(*a); });
}

}  // namespace psp::apps
