// Live sensor sources behind one interface (docs/live.md): the native UDP protocol, SlimeVR
// trackers (live/slimevr.h) and the replay of a recording. A source owns its socket or file;
// `poll` appends what arrived to a caller-owned buffer (reserved once: nothing is allocated per
// sample once the devices are known).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "io/imu_recording.h"
#include "live/sensor_sample.h"
#include "net/udp.h"

namespace psp::live {

struct SourceStats {
  long datagrams = 0, samples = 0;
  long malformed = 0;  // datagrams or packets that failed to decode (counted, ignored)
  long ignored = 0;    // well-formed but not sensor data (pings, battery, unknown types)
};

class SensorSource {
 public:
  virtual ~SensorSource() = default;
  /// Waits up to timeout_s for data and appends the samples to `out`; false once the source has
  /// ended (replay finished), true otherwise (also on a timeout with nothing new).
  virtual bool poll(double timeout_s, std::vector<SensorSample>& out) = 0;
  virtual int device_count() const = 0;
  /// A stable name, what a sensor map (live/sensor_map.h) refers to: "0".."255" for the native
  /// protocol and replay, "MAC/N" for SlimeVR.
  virtual std::string device_name(int device) const = 0;
  virtual std::string describe() const = 0;
  /// The recording behind a replay (its wearer), else null.
  virtual const io::ImuRecording* recording() const { return nullptr; }
  /// Network sources: accept datagrams only from these senders (others are counted in stats).
  virtual void set_allow(const net::AllowList&) {}
  const SourceStats& stats() const { return stats_; }

 protected:
  SourceStats stats_;
};

/// The native protocol (live/native_protocol.h) on a UDP port.
class NativeUdpSource : public SensorSource {
 public:
  explicit NativeUdpSource(int port);
  bool poll(double timeout_s, std::vector<SensorSample>& out) override;
  int device_count() const override { return 256; }
  std::string device_name(int device) const override { return std::to_string(device); }
  std::string describe() const override;
  int port() const { return socket_.port(); }
  void set_allow(const net::AllowList& a) override { socket_.set_allow(a); }
  long refused() const { return socket_.refused(); }

 private:
  net::UdpSocket socket_;
  std::vector<std::uint8_t> buf_;
};

struct ReplayParams {
  double speed = 1;   // 1 = real rate (60 Hz), 0 = as fast as the consumer takes frames
  bool loop = false;  // start again at the end (soak tests)
  long max_frames =
      0;  // stop after this many frames in total (0: the recording, or forever when looping)
};

/// A recording (docs/recording.md) replayed as the six sensors "0".."5" would send it: calibrated
/// recordings as calibrated samples, raw ones as raw (specific force in S).
class ReplaySource : public SensorSource {
 public:
  ReplaySource(io::ImuRecording rec, const ReplayParams& p);
  bool poll(double timeout_s, std::vector<SensorSample>& out) override;
  int device_count() const override { return kImus; }
  std::string device_name(int device) const override { return std::to_string(device); }
  std::string describe() const override;
  const io::ImuRecording* recording() const override { return &rec_; }
  long frames_sent() const { return sent_; }

 private:
  io::ImuRecording rec_;
  ReplayParams p_;
  long sent_ = 0;
  double start_s_ = -1;
};

/// "udp:PORT", "slimevr[:PORT]" (default 6969) or "replay:FILE[@SPEED]" (SPEED 0 = as fast as
/// possible; default 1). Throws psp::Error naming the option.
std::unique_ptr<SensorSource> open_source(const std::string& spec);

/// The samples of recording frame t (sensor i = device i), time t / fps.
void recording_samples(const io::ImuRecording& rec, long t, double time_s, SensorSample* out6);

}  // namespace psp::live
