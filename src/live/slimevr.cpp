#include "live/slimevr.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace psp::live {

namespace {

enum : std::int32_t {
  kRotation = 1,
  kHandshake = 3,
  kAccel = 4,
  kSensorInfo = 15,
  kRotationData = 17,
  kRotAcc = 23,
  kBundle = 100
};

struct Reader {  // big-endian, bounds-checked
  const std::uint8_t* p;
  std::size_t left;
  bool ok = true;
  bool need(std::size_t n) { return ok = ok && left >= n; }
  std::uint64_t uint(int bytes) {
    if (!need(std::size_t(bytes))) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
    p += bytes, left -= std::size_t(bytes);
    return v;
  }
  std::int32_t i32() { return std::int32_t(std::uint32_t(uint(4))); }
  std::int16_t i16() { return std::int16_t(std::uint16_t(uint(2))); }
  float f32() {
    const std::uint32_t u = std::uint32_t(uint(4));
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
};

struct Writer {
  std::vector<std::uint8_t> b;
  void uint(std::uint64_t v, int bytes) {
    for (int i = bytes - 1; i >= 0; --i) b.push_back(std::uint8_t(v >> (8 * i)));
  }
  void f32(double d) {
    const float f = float(d);
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    uint(u, 4);
  }
};

Writer header(std::int32_t type, std::int64_t number) {
  Writer w;
  w.uint(std::uint32_t(type), 4);
  w.uint(std::uint64_t(number), 8);
  return w;
}

bool unit(const Quat& q) { return std::abs(q.norm() - 1) < 0.05; }  // Q15 rounding stays far inside

// one packet body (type known); false if malformed
bool parse_body(std::int32_t type, Reader& r, SlimeEvent& e) {
  switch (type) {
    case kHandshake: {
      e.kind = SlimeEvent::handshake;
      for (int i = 0; i < 7 && r.left >= 4; ++i) r.i32();  // board, imu, mcu, imu info x 3, build
      if (r.left >= 1) {
        const std::size_t len = std::size_t(r.uint(1));
        if (!r.need(len)) return false;
        r.p += len, r.left -= len;
      }
      if (r.left >= 6)
        for (auto& m : e.mac) m = std::uint8_t(r.uint(1));
      return true;
    }
    case kRotation:
    case kRotationData: {
      if (type == kRotationData) {
        e.sensor = int(r.uint(1));
        if (r.uint(1) != 1) {  // 2 = a magnetometer correction, not an orientation
          e.kind = SlimeEvent::ignored;
          return r.ok;
        }
      }
      const float x = r.f32(), y = r.f32(), z = r.f32(), w = r.f32();
      e.kind = SlimeEvent::rotation;
      e.q = Quat(w, x, y, z);
      return r.ok && unit(e.q);
    }
    case kAccel: {
      const float x = r.f32(), y = r.f32(), z = r.f32();
      e.kind = SlimeEvent::acceleration;
      e.acc = Vec3(x, y, z);
      if (r.left >= 1) e.sensor = int(r.uint(1));
      return r.ok && e.acc.allFinite();
    }
    case kRotAcc: {
      e.sensor = int(r.uint(1));
      double q[4], a[3];
      for (double& v : q) v = r.i16() / 32768.0;
      for (double& v : a) v = r.i16() / 128.0;
      e.kind = SlimeEvent::rotation_acceleration;
      e.q = Quat(q[3], q[0], q[1], q[2]);
      e.acc = Vec3(a[0], a[1], a[2]);
      return r.ok && unit(e.q);
    }
    case kSensorInfo:
      e.kind = SlimeEvent::sensor_info;
      e.sensor = int(r.uint(1));
      e.status = r.left >= 1 ? int(r.uint(1)) : 0;
      return r.ok;
    default:
      e.kind = SlimeEvent::ignored;
      return true;
  }
}

}  // namespace

int parse_slimevr(const std::uint8_t* data, std::size_t size, SlimeEvent* ev, int cap) {
  Reader r{data, size};
  const std::int32_t type = r.i32();
  const std::int64_t number = std::int64_t(r.uint(8));
  if (!r.ok || cap < 1) return -1;
  if (type != kBundle) {
    ev[0] = SlimeEvent{};
    ev[0].number = number;
    return parse_body(type, r, ev[0]) ? 1 : -1;
  }
  int n = 0;
  while (r.left > 0) {
    const std::size_t len = std::size_t(r.uint(2));
    if (!r.need(len) || len < 4 || n >= cap) return -1;
    Reader sub{r.p, len};
    r.p += len, r.left -= len;
    const std::int32_t t = sub.i32();
    if (t == kBundle) return -1;
    ev[n] = SlimeEvent{};
    if (!parse_body(t, sub, ev[n])) return -1;
    ++n;
  }
  return n;
}

std::vector<std::uint8_t> slimevr_handshake(std::int64_t number,
                                            const std::array<std::uint8_t, 6>& mac,
                                            const std::string& fw) {
  Writer w = header(kHandshake, number);
  for (int v : {0, 0, 0, 0, 0, 0, 1})
    w.uint(std::uint32_t(v), 4);  // board, imu, mcu, imu info, build
  w.uint(fw.size(), 1);
  for (char c : fw) w.b.push_back(std::uint8_t(c));
  for (auto m : mac) w.b.push_back(m);
  return w.b;
}

std::vector<std::uint8_t> slimevr_rotation_acceleration(std::int64_t number, int sensor,
                                                        const Quat& q, const Vec3& a) {
  Writer w = header(kRotAcc, number);
  w.uint(std::uint8_t(sensor), 1);
  auto q15 = [](double v) {
    return std::uint16_t(std::int16_t(std::lround(std::clamp(v, -1.0, 32767.0 / 32768) * 32768)));
  };
  auto a7 = [](double v) {
    return std::uint16_t(std::int16_t(std::lround(std::clamp(v * 128, -32768.0, 32767.0))));
  };
  for (double v : {q.x(), q.y(), q.z(), q.w()}) w.uint(q15(v), 2);
  for (int k = 0; k < 3; ++k) w.uint(a7(a[k]), 2);
  return w.b;
}

std::vector<std::uint8_t> slimevr_rotation_data(std::int64_t number, int sensor, const Quat& q) {
  Writer w = header(kRotationData, number);
  w.uint(std::uint8_t(sensor), 1);
  w.uint(1, 1);
  for (double v : {q.x(), q.y(), q.z(), q.w()}) w.f32(v);
  w.uint(0, 1);
  return w.b;
}

std::vector<std::uint8_t> slimevr_acceleration(std::int64_t number, int sensor, const Vec3& a) {
  Writer w = header(kAccel, number);
  for (int k = 0; k < 3; ++k) w.f32(a[k]);
  w.uint(std::uint8_t(sensor), 1);
  return w.b;
}

std::vector<std::uint8_t> slimevr_heartbeat(std::int64_t number) { return header(1, number).b; }

std::vector<std::uint8_t> slimevr_sensor_info_ack(int sensor, int status) {
  Writer w;
  w.uint(kSensorInfo, 4);
  w.uint(std::uint8_t(sensor), 1);
  w.uint(std::uint8_t(status), 1);
  return w.b;
}

std::vector<std::uint8_t> slimevr_handshake_reply() {
  std::vector<std::uint8_t> b(14, 0);
  b[0] = 3;
  std::memcpy(b.data() + 1, "Hey OVR =D 5", 12);
  return b;
}

SlimeVrSource::SlimeVrSource(int port) : socket_(port), buf_(65536) {
  trackers_.reserve(64);
  devices_.reserve(256);
}

std::string SlimeVrSource::describe() const {
  return "SlimeVR trackers on UDP 0.0.0.0:" + std::to_string(port()) +
         " (every interface), senders: " + socket_.allow().describe();
}

int SlimeVrSource::tracker_of(const net::Endpoint& e) const {
  for (size_t i = 0; i < trackers_.size(); ++i)
    if (trackers_[i].active && trackers_[i].from.addr.sin_addr.s_addr == e.addr.sin_addr.s_addr &&
        trackers_[i].from.addr.sin_port == e.addr.sin_port)
      return int(i);
  return -1;
}

int SlimeVrSource::live_trackers() const {
  return int(
      std::count_if(trackers_.begin(), trackers_.end(), [](const Tracker& t) { return t.active; }));
}

// the tracker slot for a handshake: the same id again (a reconnect, maybe from a new port), a free
// or expired slot, a new one while below the limit; -1 when every slot holds a live tracker
int SlimeVrSource::admit(const net::Endpoint& from, const std::string& id, double now) {
  for (size_t i = 0; i < trackers_.size(); ++i)
    if (trackers_[i].id == id) {
      trackers_[i].from = from, trackers_[i].active = true;
      return int(i);
    }
  for (Tracker& t : trackers_)
    if (t.active && now - t.last_packet_s > kExpireS) t.active = false;
  Tracker fresh{from, id};
  fresh.last_packet_s = now;
  for (size_t i = 0; i < trackers_.size(); ++i)
    if (!trackers_[i].active) {
      for (Device& d :
           devices_)  // the old tracker's devices keep their names, detached from the slot
        if (d.tracker == int(i)) d.tracker = -1;
      trackers_[i] = fresh;
      return int(i);
    }
  if (int(trackers_.size()) >= kMaxTrackers) return -1;
  trackers_.push_back(fresh);
  return int(trackers_.size()) - 1;
}

int SlimeVrSource::device_of(int tracker, int sensor) {
  for (size_t i = 0; i < devices_.size(); ++i)
    if (devices_[i].tracker == tracker && devices_[i].sensor == sensor) return int(i);
  const std::string name = trackers_[size_t(tracker)].id + "/" + std::to_string(sensor);
  for (size_t i = 0; i < devices_.size();
       ++i)  // a tracker that came back: its old device, its old index
    if (devices_[i].tracker < 0 && devices_[i].name == name) {
      devices_[i].tracker = tracker;
      return int(i);
    }
  if (int(devices_.size()) >= kMaxDevices) return -1;
  devices_.push_back({tracker, sensor, name});
  return int(devices_.size()) - 1;
}

void SlimeVrSource::handle(int tracker, const SlimeEvent& ev, double now,
                           std::vector<SensorSample>& out) {
  switch (ev.kind) {
    case SlimeEvent::sensor_info: {
      if (device_of(tracker, ev.sensor) < 0) return;
      std::uint8_t ack[6] = {
          0, 0, 0, kSensorInfo, std::uint8_t(ev.sensor), std::uint8_t(ev.status)};
      socket_.send(ack, sizeof ack, trackers_[size_t(tracker)].from);
      return;
    }
    case SlimeEvent::acceleration: {
      const int d = device_of(tracker, ev.sensor);
      if (d >= 0) devices_[size_t(d)].acc = ev.acc;
      return;
    }
    case SlimeEvent::rotation:
    case SlimeEvent::rotation_acceleration: {
      const int d = device_of(tracker, ev.sensor);
      if (d < 0) {
        ++stats_.ignored;
        return;
      }
      if (ev.kind == SlimeEvent::rotation_acceleration) devices_[size_t(d)].acc = ev.acc;
      SensorSample s;
      s.device = d;
      s.t_s = s.arrival_s = now;  // SlimeVR packets carry no sample time
      s.q = ev.q.normalized();
      s.acc = devices_[size_t(d)].acc;
      s.acc_kind = AccKind::free_s;
      s.has_gyro = false;
      out.push_back(s);
      ++stats_.samples;
      return;
    }
    default:
      ++stats_.ignored;
  }
}

void SlimeVrSource::send_heartbeats(double now) {
  for (Tracker& t : trackers_) {
    if (!t.active || now - t.last_heartbeat_s < 0.5) continue;
    std::uint8_t hb[12] = {0, 0, 0, 1};
    const std::int64_t k = ++heartbeat_number_;
    for (int i = 0; i < 8; ++i) hb[4 + i] = std::uint8_t(std::uint64_t(k) >> (8 * (7 - i)));
    socket_.send(hb, sizeof hb, t.from);
    t.last_heartbeat_s = now;
  }
}

bool SlimeVrSource::poll(double timeout_s, std::vector<SensorSample>& out) {
  SlimeEvent ev[64];
  double wait = timeout_s;
  send_heartbeats(steady_seconds());
  for (;;) {
    net::Endpoint from;
    const std::size_t n = socket_.receive(buf_.data(), buf_.size(), wait, &from);
    if (n == 0) return true;
    wait = 0;
    ++stats_.datagrams;
    const double now = steady_seconds();
    const int count = parse_slimevr(buf_.data(), n, ev, 64);
    if (count < 0) {
      ++stats_.malformed;
      continue;
    }
    int t = tracker_of(from);
    if (count == 1 && ev[0].kind == SlimeEvent::handshake) {
      if (t < 0) {
        const auto& m = ev[0].mac;
        const bool zero = std::all_of(m.begin(), m.end(), [](std::uint8_t b) { return b == 0; });
        t = admit(from,
                  zero ? from.describe()
                       : fmt::format("{:02x}:{:02x}:{:02x}:{:02x}:{:02x}:{:02x}", m[0], m[1], m[2],
                                     m[3], m[4], m[5]),
                  now);
        if (t < 0) {  // full of live trackers: not answered (the firmware retries)
          ++refused_;
          continue;
        }
        device_of(t, 0);
      }
      trackers_[size_t(t)].last_packet_s = now;
      trackers_[size_t(t)].last_number = -1;  // a reconnecting tracker restarts its numbering
      const auto reply = slimevr_handshake_reply();
      socket_.send(reply.data(), reply.size(), from);
      continue;
    }
    if (t < 0) {  // no handshake yet: the firmware keeps sending one until answered
      ++stats_.ignored;
      continue;
    }
    Tracker& tr = trackers_[size_t(t)];
    tr.last_packet_s = now;
    if (ev[0].number != 0 && ev[0].number <= tr.last_number) {  // older than one already seen
      ++late_;
      ++stats_.ignored;
      continue;
    }
    if (ev[0].number != 0) tr.last_number = ev[0].number;
    for (int i = 0; i < count; ++i) handle(t, ev[i], now, out);
  }
}

}  // namespace psp::live
