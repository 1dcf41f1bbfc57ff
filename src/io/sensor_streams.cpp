#include "io/sensor_streams.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace psp::io {

namespace {

constexpr double kG = 9.80665;
constexpr double kPi = 3.14159265358979323846;

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Channel {
  const char* name;
  const std::vector<Vec3>* v;
};

std::vector<Channel> channels(const SensorStream& s) {
  std::vector<Channel> c;
  if (!s.acc.empty()) c.push_back({"acc", &s.acc});
  if (!s.gyro.empty()) c.push_back({"gyro", &s.gyro});
  if (!s.mag.empty()) c.push_back({"mag", &s.mag});
  return c;
}

std::string vec_text(const Vec3& v) {
  return fmt::format("({:g}, {:g}, {:g})", v.x(), v.y(), v.z());
}

void check_time(const SensorStream& s, std::vector<StreamIssue>& out) {
  for (size_t i = 1; i < s.t_s.size(); ++i)
    if (!(s.t_s[i] > s.t_s[i - 1])) {
      out.push_back({s.name, "time",
                     fmt::format("sample {}: time {} from {:g} s to {:g} s", i + 1,
                                 s.t_s[i] < s.t_s[i - 1] ? "goes back" : "does not advance",
                                 s.t_s[i - 1], s.t_s[i])});
      return;
    }
}

// flat (every finite sample the same), clipped (a plateau at the channel's extreme), NaN runs
void check_channel(const SensorStream& s, const Channel& c, const StreamCheckParams& p,
                   std::vector<StreamIssue>& out) {
  const auto& v = *c.v;
  if (v.size() != s.t_s.size()) {
    out.push_back({s.name, c.name, fmt::format("{} values for {} times", v.size(), s.t_s.size())});
    return;
  }
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  size_t finite = 0, run = 0, worst_run = 0, worst_end = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].allFinite()) {
      if (++run > worst_run) worst_run = run, worst_end = i;
      continue;
    }
    run = 0;
    ++finite;
    lo = lo.cwiseMin(v[i]), hi = hi.cwiseMax(v[i]);
  }
  if (worst_run > 1) {
    const double dur = s.t_s[worst_end] - s.t_s[worst_end + 1 - worst_run];
    if (dur > p.max_nan_run_s)
      out.push_back({s.name, c.name,
                     fmt::format("{} NaN samples in a row ({:.2f} s from {:g} s): a lost sensor?",
                                 worst_run, dur, s.t_s[worst_end + 1 - worst_run])});
  }
  if (finite == 0) {
    out.push_back({s.name, c.name, "no finite sample"});
    return;
  }
  if (finite > 1 && (hi - lo).cwiseAbs().maxCoeff() == 0) {
    out.push_back({s.name, c.name, "flat: every sample is " + vec_text(lo) + " (a dead channel?)"});
    return;
  }
  for (int k = 0; k < 3; ++k) {  // a plateau at the extreme: the sensor saturated there
    const double ext = std::max(std::abs(lo[k]), std::abs(hi[k]));
    if (!(ext > 0)) continue;
    if (hi[k] == lo[k]) {  // one axis never moves while the others do
      out.push_back({s.name, c.name, fmt::format("axis {} stuck at {:g}", "xyz"[k], lo[k])});
      continue;
    }
    // samples in runs of >= 3 at the extreme (a smooth signal only touches its peak)
    size_t at = 0, run_at = 0;
    for (size_t i = 0; i <= v.size(); ++i) {
      const bool pinned =
          i < v.size() && v[i].allFinite() && std::abs(std::abs(v[i][k]) - ext) <= 1e-9 * ext;
      if (pinned) {
        ++run_at;
        continue;
      }
      if (run_at >= 3) at += run_at;
      run_at = 0;
    }
    if (at > 0 && double(at) > p.clip_fraction * double(finite))
      out.push_back({s.name, c.name,
                     fmt::format("clipped: {} samples ({:.1f} %) of axis {} at +-{:g}", at,
                                 100.0 * double(at) / double(finite), "xyz"[k], ext)});
  }
}

void check_copies(const SensorStream& s, std::vector<StreamIssue>& out) {
  const auto c = channels(s);
  std::vector<bool> copy(c.size(), false);  // each copy is reported once, against the first
  for (size_t a = 0; a < c.size(); ++a)
    for (size_t b = a + 1; b < c.size(); ++b) {
      if (copy[a] || copy[b]) continue;
      const auto &x = *c[a].v, &y = *c[b].v;
      if (x.size() != y.size() || x.empty()) continue;
      bool same = true;
      for (size_t i = 0; i < x.size() && same; ++i)
        same = (!x[i].allFinite() && !y[i].allFinite()) || x[i] == y[i];
      copy[b] = same;
      if (same)
        out.push_back(
            {s.name, c[b].name,
             fmt::format("an exact copy of the {} channel (a column map pointing twice at "
                         "the same columns?)",
                         c[a].name)});
    }
}

void check_units(const SensorStream& s, const StreamCheckParams& p, std::vector<StreamIssue>& out) {
  if (s.acc.empty()) return;
  std::vector<double> m;
  for (const Vec3& a : s.acc)
    if (a.allFinite()) m.push_back(a.norm());
  const AccUnit acc = detect_acc_unit(s);
  if (acc == AccUnit::unknown) {
    out.push_back({s.name, "acc",
                   fmt::format("median magnitude {:.3g}: neither ~1 (g) nor ~9.81 (m/s^2); a worn "
                               "accelerometer reads gravity on average",
                               median(m))});
    return;
  }
  if (p.declared_acc != AccUnit::unknown && p.declared_acc != acc)
    out.push_back({s.name, "acc",
                   fmt::format("labelled {} but reads like {} (median magnitude {:.3g})",
                               unit_name(p.declared_acc), unit_name(acc), median(m))});
  if (s.gyro.empty()) return;
  const GyroUnit gyro = detect_gyro_unit(s, acc);
  if (p.declared_gyro != GyroUnit::unknown && gyro != GyroUnit::unknown && p.declared_gyro != gyro)
    out.push_back({s.name, "gyro",
                   fmt::format("labelled {} but turns like {} against the gravity direction the "
                               "accelerometer sees",
                               unit_name(p.declared_gyro), unit_name(gyro))});
}

// Hann-windowed sinc low-pass, cutoff fc (Hz), half-width T (s)
double kernel(double tau, double fc, double T) {
  if (std::abs(tau) >= T) return 0;
  const double x = 2 * fc * tau;
  const double sinc = std::abs(x) < 1e-12 ? 1.0 : std::sin(kPi * x) / (kPi * x);
  return sinc * 0.5 * (1 + std::cos(kPi * tau / T));
}

Vec3 filtered(const SensorStream& s, const std::vector<Vec3>& v, double t, double fc, double T) {
  const auto& ts = s.t_s;
  size_t i = size_t(std::lower_bound(ts.begin(), ts.end(), t - T) - ts.begin());
  Vec3 acc = Vec3::Zero();
  double wsum = 0;
  for (; i < ts.size() && ts[i] < t + T; ++i) {
    if (!v[i].allFinite()) continue;
    const double w = kernel(ts[i] - t, fc, T);
    acc += w * v[i], wsum += w;
  }
  return wsum > 1e-9 ? Vec3(acc / wsum) : Vec3::Constant(std::nan(""));
}

// Catmull-Rom through the neighbours of t (t_i <= t < t_i+1), end points repeated
Vec3 interpolated(const SensorStream& s, const std::vector<Vec3>& v, double t) {
  const auto& ts = s.t_s;
  const size_t n = ts.size();
  size_t i = size_t(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin());
  i = i == 0 ? 0 : i - 1;
  if (i + 1 >= n) return v[n - 1];
  const double u = (t - ts[i]) / (ts[i + 1] - ts[i]);
  const Vec3& p1 = v[i];
  const Vec3& p2 = v[i + 1];
  const Vec3& p0 = i > 0 ? v[i - 1] : p1;
  const Vec3& p3 = i + 2 < n ? v[i + 2] : p2;
  return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u +
                (-p0 + 3 * p1 - 3 * p2 + p3) * u * u * u);
}

Quat slerped(const SensorStream& s, double t) {
  const auto& ts = s.t_s;
  size_t i = size_t(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin());
  i = i == 0 ? 0 : i - 1;
  if (i + 1 >= ts.size()) return s.q.back();
  return s.q[i].slerp((t - ts[i]) / (ts[i + 1] - ts[i]), s.q[i + 1]);  // Eigen takes the short arc
}

}  // namespace

const char* unit_name(AccUnit u) {
  return u == AccUnit::g ? "g" : u == AccUnit::m_s2 ? "m/s^2" : "unknown";
}
const char* unit_name(GyroUnit u) {
  return u == GyroUnit::deg_s ? "deg/s" : u == GyroUnit::rad_s ? "rad/s" : "unknown";
}

bool parse_unit(std::string_view t, AccUnit* out) {
  if (t == "g") return *out = AccUnit::g, true;
  if (t == "m/s^2" || t == "m/s2" || t == "m s-2" || t == "ms-2") return *out = AccUnit::m_s2, true;
  return false;
}
bool parse_unit(std::string_view t, GyroUnit* out) {
  if (t == "deg/s" || t == "dps" || t == "deg s-1" || t == "\xc2\xb0/s")
    return *out = GyroUnit::deg_s, true;
  if (t == "rad/s" || t == "rad s-1") return *out = GyroUnit::rad_s, true;
  return false;
}

std::string StreamIssue::message() const { return sensor + ": " + channel + ": " + problem; }

AccUnit detect_acc_unit(const SensorStream& s) {
  std::vector<double> m;
  for (const Vec3& a : s.acc)
    if (a.allFinite()) m.push_back(a.norm());
  if (m.empty()) return AccUnit::unknown;
  const double med = median(m);
  if (med > 0.6 && med < 1.6) return AccUnit::g;
  if (med > 6 && med < 16) return AccUnit::m_s2;
  return AccUnit::unknown;
}

GyroUnit detect_gyro_unit(const SensorStream& s, AccUnit acc_unit) {
  if (s.acc.size() != s.t_s.size() || s.gyro.size() != s.t_s.size() || acc_unit == AccUnit::unknown)
    return GyroUnit::unknown;
  const double g = acc_unit == AccUnit::g ? 1.0 : kG;
  auto quiet = [&](size_t i) {  // near 1 g: the accelerometer sees mostly gravity
    return s.acc[i].allFinite() && std::abs(s.acc[i].norm() - g) < 0.15 * g;
  };
  double seen = 0, integrated = 0;
  int windows = 0;
  size_t a = 0;
  for (size_t b = 1; b < s.t_s.size(); ++b) {
    if (s.t_s[b] - s.t_s[a] < 0.2) continue;
    if (quiet(a) && quiet(b)) {
      double turn = 0;
      bool ok = true;
      for (size_t i = a; i < b; ++i) {
        ok = ok && s.gyro[i].allFinite();
        if (ok) turn += s.gyro[i].norm() * (s.t_s[i + 1] - s.t_s[i]);
      }
      const double c = s.acc[a].normalized().dot(s.acc[b].normalized());
      const double angle = std::acos(std::clamp(c, -1.0, 1.0));
      if (ok && angle > 2 * kPi / 180) seen += angle, integrated += turn, ++windows;
    }
    a = b;
  }
  if (windows < 5 || !(integrated > 0)) return GyroUnit::unknown;
  const double ratio = seen / integrated;  // <= 1 in rad/s, 1/57 of that in deg/s
  if (ratio < 0.1) return GyroUnit::deg_s;
  if (ratio > 0.25) return GyroUnit::rad_s;
  return GyroUnit::unknown;
}

std::vector<StreamIssue> check_stream(const SensorStream& s, const StreamCheckParams& p) {
  std::vector<StreamIssue> out;
  if (s.t_s.size() < 2) {
    out.push_back({s.name, "time", fmt::format("{} samples: too short", s.t_s.size())});
    return out;
  }
  check_time(s, out);
  for (const Channel& c : channels(s)) check_channel(s, c, p, out);
  if (!s.q.empty() && s.q.size() != s.t_s.size())
    out.push_back(
        {s.name, "quat", fmt::format("{} values for {} times", s.q.size(), s.t_s.size())});
  check_copies(s, out);
  if (out.empty()) check_units(s, p, out);  // on channels known to be sound
  return out;
}

void to_si(SensorStream& s, AccUnit acc, GyroUnit gyro) {
  if (acc == AccUnit::g)
    for (Vec3& a : s.acc) a *= kG;
  if (gyro == GyroUnit::deg_s)
    for (Vec3& w : s.gyro) w *= kPi / 180;
}

double median_rate(const SensorStream& s) {
  if (s.t_s.size() < 2) return 0;
  std::vector<double> dt;
  for (size_t i = 1; i < s.t_s.size(); ++i) dt.push_back(s.t_s[i] - s.t_s[i - 1]);
  const double d = median(dt);
  return d > 0 ? 1 / d : 0;
}

SensorStream resample_stream(const SensorStream& s, double fps) {
  if (s.t_s.empty()) return resample_stream(s, fps, 0, -1);
  return resample_stream(s, fps, s.t_s.front(), s.t_s.back());
}

SensorStream resample_stream(const SensorStream& s, double fps, double t_start, double t_end) {
  SensorStream o;
  o.name = s.name;
  if (s.t_s.size() < 2 || !(fps > 0) || !(t_end >= t_start)) return o;
  const double rate = median_rate(s), fc = 0.4 * fps, T = 4 / fc;  // ~4 lobes each side
  const bool filter = rate > 1.2 * fps;
  for (double t = t_start; t <= t_end + 1e-9; t = t_start + double(o.t_s.size()) / fps)
    o.t_s.push_back(t);
  auto channel = [&](const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    if (in.size() != s.t_s.size()) return;
    out.reserve(o.t_s.size());
    for (double t : o.t_s)
      out.push_back(filter ? filtered(s, in, t, fc, T) : interpolated(s, in, t));
  };
  channel(s.acc, o.acc);
  channel(s.gyro, o.gyro);
  channel(s.mag, o.mag);
  if (s.q.size() == s.t_s.size())
    for (double t : o.t_s) o.q.push_back(slerped(s, t));
  return o;
}

}  // namespace psp::io
