// SlimeVR trackers (field_survey 2.1; the tracker -> server UDP protocol of SlimeVR-Server,
// port 6969). Every packet: i32 type, i64 packet number (big-endian), payload. Used here:
//   3  handshake: board, imu, mcu, 3 x imu info, firmware build (i32 each), firmware (u8 length +
//      ASCII), MAC (6 B); the server answers "\x03Hey OVR =D 5"
//   1  rotation (sensor 0): qx qy qz qw f32;  17 rotation data: sensor u8, data type u8 (1 =
//      normal), qx qy qz qw f32, accuracy u8;  4 acceleration: ax ay az f32 [, sensor u8]
//   23 rotation and acceleration: sensor u8, qx qy qz qw i16 (Q15), ax ay az i16 (1/2^7 m/s^2)
//   100 bundle: repeated (u16 length, i32 type, payload) without packet numbers
// 15 sensor info registers a sensor and is acknowledged (i32 15, sensor u8, status u8); every
// connected tracker gets a heartbeat (i32 1, i64 number) twice a second, without which the
// firmware drops the connection after a few seconds; everything else (ping, battery, ...) is
// ignored.
// Orientation: the tracker's fusion frame I (6-axis: one per tracker, so calibrate with
// --per-sensor); acceleration: gravity-free, sensor frame; no angular velocity (derived).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "live/sensor_source.h"

namespace psp::live {

constexpr int kSlimeVrPort = 6969;

struct SlimeEvent {
  enum Kind {
    handshake,
    sensor_info,
    rotation,
    acceleration,
    rotation_acceleration,
    ignored
  } kind = ignored;
  int sensor = 0, status = 0;  // status: sensor info's sensor state
  Quat q = Quat::Identity();
  Vec3 acc = Vec3::Zero();
  std::array<std::uint8_t, 6> mac{};
  std::int64_t number = 0;  // the packet number (0 inside bundles)
};

/// Decodes one datagram into up to `cap` events; returns the count, or -1 if it is malformed
/// (too short for its type, bad quaternion, broken bundle).
int parse_slimevr(const std::uint8_t* data, std::size_t size, SlimeEvent* events, int cap);

/// Packet builders (what a tracker sends; for tests and `psp send --to slimevr:...`).
std::vector<std::uint8_t> slimevr_handshake(std::int64_t number,
                                            const std::array<std::uint8_t, 6>& mac,
                                            const std::string& firmware = "psp-sim");
std::vector<std::uint8_t> slimevr_rotation_acceleration(std::int64_t number, int sensor,
                                                        const Quat& q, const Vec3& acc);
std::vector<std::uint8_t> slimevr_rotation_data(std::int64_t number, int sensor, const Quat& q);
std::vector<std::uint8_t> slimevr_acceleration(std::int64_t number, int sensor, const Vec3& acc);
/// The server's handshake answer, heartbeat and sensor-info acknowledgement.
std::vector<std::uint8_t> slimevr_handshake_reply();
std::vector<std::uint8_t> slimevr_heartbeat(std::int64_t number);
std::vector<std::uint8_t> slimevr_sensor_info_ack(int sensor, int status);

class SlimeVrSource : public SensorSource {
 public:
  explicit SlimeVrSource(int port = kSlimeVrPort);
  bool poll(double timeout_s, std::vector<SensorSample>& out) override;
  int device_count() const override { return int(devices_.size()); }
  std::string device_name(int device) const override { return devices_[size_t(device)].name; }
  std::string describe() const override;
  int port() const { return socket_.port(); }
  long late_packets() const { return late_; }
  void set_allow(const net::AllowList& a) override { socket_.set_allow(a); }
  long refused_handshakes() const { return refused_; }
  int live_trackers() const;

 private:
  struct Tracker {
    net::Endpoint from;
    std::string id;  // MAC, or ip:port when the MAC is zero
    std::int64_t last_number = -1;
    double last_heartbeat_s = 0;
    double last_packet_s = 0;
    bool active = true;  // false: expired, its slot free (its devices keep their names)
  };
  // Bounds against a flood of spoofed handshakes (issue 16: 20k of them grew the table without
  // limit and real trackers came back under stale identities with 0 frames): a tracker is keyed by
  // its MAC (a reconnect from a new port keeps its devices), at most kMaxTrackers are live, one
  // silent for kExpireS makes room, and at most kMaxDevices devices are ever named.
  static constexpr int kMaxTrackers = 64, kMaxDevices = 256;
  static constexpr double kExpireS = 5.0;
  int admit(const net::Endpoint& from, const std::string& id, double now);
  struct Device {
    int tracker = 0, sensor = 0;
    std::string name;
    Vec3 acc = Vec3::Zero();  // the latest acceleration (packet 4 arrives apart from rotations)
  };
  int tracker_of(const net::Endpoint& e) const;
  int device_of(int tracker, int sensor);
  void send_heartbeats(double now);
  void handle(int tracker, const SlimeEvent& ev, double now, std::vector<SensorSample>& out);

  net::UdpSocket socket_;
  std::vector<std::uint8_t> buf_;
  std::vector<Tracker> trackers_;
  std::vector<Device> devices_;
  std::int64_t heartbeat_number_ = 0;
  long late_ = 0;
  long refused_ = 0;  // handshakes refused: the table full of live trackers
};

}  // namespace psp::live
