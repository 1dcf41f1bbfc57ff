#include "live/sensor_source.h"

#include <chrono>
#include <thread>

#include "core/error.h"
#include "live/native_protocol.h"
#include "live/slimevr.h"

namespace psp::live {

NativeUdpSource::NativeUdpSource(int port) : socket_(port), buf_(65536) {}

std::string NativeUdpSource::describe() const {
  return "native UDP on 0.0.0.0:" + std::to_string(port()) +
         " (every interface), senders: " + socket_.allow().describe();
}

bool NativeUdpSource::poll(double timeout_s, std::vector<SensorSample>& out) {
  SensorSample s[kNativeMaxSamples];
  double wait = timeout_s;
  for (;;) {  // drain everything queued, waiting only for the first datagram
    const std::size_t n = socket_.receive(buf_.data(), buf_.size(), wait);
    if (n == 0) return true;
    wait = 0;
    const double now = steady_seconds();
    ++stats_.datagrams;
    int count = 0;
    std::uint32_t seq = 0;
    if (decode_native(buf_.data(), n, s, &count, &seq) != DecodeStatus::ok) {
      ++stats_.malformed;
      continue;
    }
    for (int i = 0; i < count; ++i) {
      s[i].arrival_s = now;
      out.push_back(s[i]);
    }
    stats_.samples += count;
  }
}

void recording_samples(const io::ImuRecording& rec, long t, double time_s, SensorSample* out) {
  const ImuFrame& f = rec.frames[size_t(t)];
  for (int i = 0; i < kImus; ++i) {
    SensorSample& s = out[i];
    s.device = i;
    s.t_s = time_s;
    s.q = Quat(f.R_mb[size_t(i)]);
    s.acc = f.acc_m[size_t(i)];
    s.gyro = f.gyro_m[size_t(i)];
    s.has_gyro = true;
    s.calibrated = rec.calibrated;
    s.acc_kind = rec.calibrated ? AccKind::free_i : AccKind::specific_force_s;
  }
}

ReplaySource::ReplaySource(io::ImuRecording rec, const ReplayParams& p)
    : rec_(std::move(rec)), p_(p) {
  if (rec_.frames.empty()) throw Error("replay: the recording has no frames");
  if (!(p_.speed >= 0)) throw Error("replay: speed must be >= 0");
}

std::string ReplaySource::describe() const {
  return "replay of " + std::to_string(rec_.frames.size()) + " frames" +
         (p_.speed > 0 ? "" : " (as fast as possible)");
}

bool ReplaySource::poll(double timeout_s, std::vector<SensorSample>& out) {
  const long n = long(rec_.frames.size());
  const long limit = p_.max_frames > 0 ? p_.max_frames : (p_.loop ? -1 : n);
  if (limit >= 0 && sent_ >= limit) return false;
  const double now = steady_seconds();
  if (start_s_ < 0) start_s_ = now;
  if (p_.speed > 0) {  // the frame is due at start + t / (fps * speed)
    const double due = start_s_ + double(sent_) / (rec_.fps * p_.speed);
    if (due > now + timeout_s) {
      std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
      return true;
    }
    if (due > now) std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
  }
  SensorSample s[kImus];
  recording_samples(rec_, sent_ % n, double(sent_) / rec_.fps, s);
  const double arrival = steady_seconds();
  for (SensorSample& x : s) {
    x.arrival_s = arrival;
    out.push_back(x);
  }
  ++sent_;
  ++stats_.datagrams;
  stats_.samples += kImus;
  return true;
}

std::unique_ptr<SensorSource> open_source(const std::string& spec) {
  const size_t c = spec.find(':');
  const std::string kind = spec.substr(0, c),
                    rest = c == std::string::npos ? "" : spec.substr(c + 1);
  if (kind == "udp") {
    if (rest.empty()) throw Error("--source " + spec + ": expected udp:PORT");
    return std::make_unique<NativeUdpSource>(net::parse_port(rest, "--source " + spec, true));
  }
  if (kind == "slimevr")
    return std::make_unique<SlimeVrSource>(
        rest.empty() ? kSlimeVrPort : net::parse_port(rest, "--source " + spec, true));
  if (kind == "replay") {
    if (rest.empty()) throw Error("--source " + spec + ": expected replay:FILE[@SPEED]");
    ReplayParams p;
    std::string file = rest;
    const size_t at = rest.rfind('@');
    if (at != std::string::npos) {
      file = rest.substr(0, at);
      try {
        p.speed = std::stod(rest.substr(at + 1));
      } catch (const std::exception&) {
        throw Error("--source " + spec + ": speed: expected a number after @");
      }
    }
    return std::make_unique<ReplaySource>(io::read_imu_recording(file), p);
  }
  throw Error("--source " + spec + ": expected udp:PORT, slimevr[:PORT] or replay:FILE[@SPEED]");
}

}  // namespace psp::live
