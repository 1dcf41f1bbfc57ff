#include "live/frame_assembler.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/field_check.h"
#include "core/text_reader.h"
#include "live/sensor_source.h"

namespace psp::live {

SensorMap load_sensor_map(const std::string& path) {
  SensorMap m;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(TextFile::load(path).content());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not JSON: " + e.what());
  }
  if (!j.is_object())
    throw Error(path + ": expected an object {\"left_forearm\": \"DEVICE\", ...}");
  for (auto it = j.begin(); it != j.end(); ++it) {
    int site = -1;
    for (int i = 0; i < kImus; ++i)
      if (it.key() == kImuNames[size_t(i)]) site = i;
    if (site < 0)
      throw Error(path + ": " + it.key() +
                  ": not a sensor site (left_forearm, right_forearm, left_lower_leg, "
                  "right_lower_leg, head, pelvis)");
    if (!it->is_string() && !it->is_number_integer())
      throw Error(path + ": " + it.key() + ": expected a device name string");
    m.device[size_t(site)] =
        it->is_string() ? it->get<std::string>() : std::to_string(it->get<int>());
  }
  for (int i = 0; i < kImus; ++i) {
    if (!j.contains(kImuNames[size_t(i)]))
      throw Error(path + ": " + kImuNames[size_t(i)] + ": missing");
    for (int k = 0; k < i; ++k)
      if (m.device[size_t(k)] == m.device[size_t(i)])
        throw Error(path + ": " + kImuNames[size_t(i)] + ": device " + m.device[size_t(i)] +
                    " is already " + kImuNames[size_t(k)]);
  }
  return m;
}

void save_sensor_map(const std::string& path, const SensorMap& m) {
  nlohmann::ordered_json j;
  for (int i = 0; i < kImus; ++i) j[kImuNames[size_t(i)]] = m.device[size_t(i)];
  write_text_file(path, j.dump(2) + "\n");
}

bool AssemblerParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(fps > 0 && fps <= 1000, "fps", fps, "in (0, 1000]")
      .need(lag_s >= 0 && lag_s <= 10, "lag_s", lag_s, "in [0, 10] s")
      .need(max_hold_frames >= 0, "max_hold_frames", max_hold_frames, ">= 0")
      .need(max_jump_s > 1, "max_jump_s", max_jump_s, "> 1 s")
      .ok();
}

void assembler_bind(AssemblerState& s, const SensorMap& map, const SensorSource& src) {
  s.site_of_device.assign(size_t(src.device_count()), -1);
  for (int d = 0; d < src.device_count(); ++d)
    for (int i = 0; i < kImus; ++i)
      if (src.device_name(d) == map.device[size_t(i)]) s.site_of_device[size_t(d)] = i;
}

namespace {

double frame_time(const AssemblerParams& p, const AssemblerState& s, long k) {
  return s.t0 + double(k) / p.fps;
}

// the ring sample nearest t within half a frame, or null
const SensorSample* nearest(const AssemblerParams& p, const AssemblerState::Site& site, double t) {
  const SensorSample* best = nullptr;
  double best_d = 0.5 / p.fps + 1e-6;
  for (int i = 0; i < site.count; ++i) {
    const SensorSample& x = site.ring[size_t(i)];
    const double d = std::abs(x.t_s - t);
    if (d < best_d) best = &x, best_d = d;
  }
  return best;
}

// the orientation's increment as an angular velocity: sensor frame (raw) or M (calibrated)
Vec3 derived_gyro(const Quat& q0, const Quat& q1, double dt, bool calibrated) {
  const Quat dq = calibrated ? q1 * q0.conjugate() : q0.conjugate() * q1;
  return rotvec_from_quat(dq) / dt;
}

void take(AssemblerState::Site& site, const SensorSample& x) {
  if (site.have && !x.has_gyro && x.t_s > site.t_last)
    site.gyro_last = derived_gyro(site.q_last, x.q, x.t_s - site.t_last, x.calibrated);
  else if (x.has_gyro)
    site.gyro_last = x.gyro;
  if (!x.acc.allFinite() || !x.gyro.allFinite()) ++site.stats.nonfinite;
  site.q_last = x.q;
  site.acc_last = x.acc;
  site.t_last = x.t_s;
  site.acc_kind = x.acc_kind;
  site.calibrated = x.calibrated;
  site.have = true;
  site.missing = 0;
}

void restart(AssemblerState& s) {
  for (auto& site : s.site) site.count = site.head = 0, site.have = false, site.missing = 0;
  s.started = false;
  s.next_index = 0;
  s.newest_t = -1e300;
}

}  // namespace

void assembler_push(const AssemblerParams& p, AssemblerState& s, const SensorSample& x) {
  const int site = x.device >= 0 && x.device < int(s.site_of_device.size())
                       ? s.site_of_device[size_t(x.device)]
                       : -1;
  if (site < 0) {
    ++s.unmapped;
    return;
  }
  if (!(std::abs(x.t_s) < 1e12)) {  // NaN, inf or not seconds: never enters the rings
    ++s.bad_time;
    return;
  }
  if (s.newest_t > -1e300 && x.t_s > s.newest_t + p.max_jump_s) {
    if (++s.jumped_in_a_row < AssemblerState::kRing) {  // one stray sample
      ++s.bad_time;
      return;
    }
    restart(s);  // the sender's clock jumped for good: a new stream
  }
  s.jumped_in_a_row = 0;
  if (s.started) {
    const double t_next = frame_time(p, s, s.next_index);
    if (x.t_s < t_next - 1.0)
      restart(s);                             // the sender's clock went back: a new stream
    else if (x.t_s < t_next - 0.5 / p.fps) {  // for a frame already emitted
      ++s.late;
      ++s.site[size_t(site)].stats.late;
      return;
    }
  }
  AssemblerState::Site& st = s.site[size_t(site)];
  st.ring[size_t(st.head)] = x;
  st.head = (st.head + 1) % AssemblerState::kRing;
  st.count = std::min(st.count + 1, AssemblerState::kRing);
  ++st.stats.samples;
  if (x.t_s > s.newest_t) s.newest_t = x.t_s;
  s.newest_arrival = x.arrival_s;
}

bool assembler_next(const AssemblerParams& p, AssemblerState& s, AssembledFrame& out) {
  if (!s.started) {
    double t0 = -1e300;  // the first moment every site has spoken
    for (const auto& site : s.site) {
      if (site.count == 0) return false;
      double first = 1e300;
      for (int i = 0; i < site.count; ++i) first = std::min(first, site.ring[size_t(i)].t_s);
      t0 = std::max(t0, first);
    }
    s.t0 = t0, s.next_index = 0, s.started = true;
  }
  double t = frame_time(p, s, s.next_index);
  if (s.newest_t >
      t + 1.0) {  // a long pause in the whole stream: skip ahead instead of replaying it
    // bounded: newest_t is at most max_jump_s past the stream (assembler_push)
    const double skip = std::floor((s.newest_t - p.lag_s - t) * p.fps);
    s.next_index += long(std::clamp(skip, 0.0, 1e12));
    t = frame_time(p, s, s.next_index);
  }
  const SensorSample* pick[kImus];
  bool complete = true;
  for (int i = 0; i < kImus; ++i)
    complete &= (pick[i] = nearest(p, s.site[size_t(i)], t)) != nullptr;
  if (!complete && s.newest_t < t + p.lag_s) return false;
  out.index = s.next_index++;
  out.t_s = t;
  out.trigger_arrival_s = s.newest_arrival;
  bool calibrated = true;
  for (int i = 0; i < kImus; ++i)
    calibrated &= pick[i] ? pick[i]->calibrated : s.site[size_t(i)].calibrated;
  for (int i = 0; i < kImus; ++i) {
    AssemblerState::Site& site = s.site[size_t(i)];
    Quat q;
    if (pick[i]) {
      take(site, *pick[i]);
      q = site.q_last;
      out.flag[size_t(i)] = kFresh;
    } else {
      ++site.missing;
      const bool lost = !site.have || site.missing > p.max_hold_frames;
      out.flag[size_t(i)] = lost ? kLost : kHeld;
      ++(lost ? site.stats.lost : site.stats.held);
      const double dt = std::min(t - site.t_last, (p.max_hold_frames + 1) / p.fps);
      const Vec3 w = site.gyro_last.allFinite() ? site.gyro_last : Vec3::Zero();
      q = lost ? site.q_last
               : (calibrated ? quat_from_rotvec(w * dt) * site.q_last
                             : site.q_last * quat_from_rotvec(w * dt));
    }
    const bool lost = out.flag[size_t(i)] == kLost;
    out.raw.R_is[size_t(i)] = q.normalized().toRotationMatrix();
    out.raw.acc_s[size_t(i)] = lost ? Vec3::Zero() : site.acc_last;
    out.raw.gyro_s[size_t(i)] = lost ? Vec3::Zero() : site.gyro_last;
    out.raw.acc_kind[size_t(i)] = lost ? AccKind::free_s : site.acc_kind;
  }
  out.calibrated = calibrated;
  return true;
}

}  // namespace psp::live
