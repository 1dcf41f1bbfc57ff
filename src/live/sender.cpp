#include "live/sender.h"

#include <algorithm>
#include <chrono>
#include <queue>
#include <random>
#include <thread>

#include "core/error.h"
#include "core/field_check.h"
#include "live/native_protocol.h"
#include "live/sensor_source.h"
#include "live/slimevr.h"
#include "net/udp.h"

namespace psp::live {

DropSpec parse_drop(const std::string& text) {
  const size_t a = text.find(':'), b = text.find(':', a == std::string::npos ? a : a + 1);
  if (a == std::string::npos || b == std::string::npos)
    throw Error("--drop " + text + ": expected SENSOR:T0:T1");
  DropSpec d;
  const std::string name = text.substr(0, a);
  d.site = -1;
  for (int i = 0; i < kImus; ++i)
    if (name == kImuNames[size_t(i)] || name == std::to_string(i)) d.site = i;
  if (d.site < 0)
    throw Error("--drop " + text +
                ": SENSOR: expected a site name (left_forearm, ...) or 0-5, got '" + name + "'");
  try {
    d.t0 = std::stod(text.substr(a + 1, b - a - 1));
    d.t1 = std::stod(text.substr(b + 1));
  } catch (const std::exception&) {
    throw Error("--drop " + text + ": T0:T1: expected seconds");
  }
  if (!(d.t1 > d.t0)) throw Error("--drop " + text + ": T1 must be after T0");
  return d;
}

bool SendParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(loss >= 0 && loss < 1, "loss", loss, "in [0, 1)")
      .need(jitter_ms >= 0, "jitter_ms", jitter_ms, ">= 0")
      .need(speed > 0, "speed", speed, "> 0")
      .need(max_frames >= 0, "max_frames", double(max_frames), ">= 0")
      .need(repeat >= 1, "repeat", double(repeat), ">= 1")
      .need(lead_in_s >= 0, "lead_in_s", lead_in_s, ">= 0 s")
      .ok();
}

namespace {

struct Pending {
  double due;  // wall time after the start, s
  long order;  // tie-break: the original order
  int socket;  // which socket sends it (SlimeVR: one per tracker)
  std::vector<std::uint8_t> bytes;
  bool operator>(const Pending& o) const { return due != o.due ? due > o.due : order > o.order; }
};

}  // namespace

SendSummary send_recording(const io::ImuRecording& rec, const std::string& to, const SendParams& p,
                           const std::atomic<bool>* stop) {
  std::string err;
  if (!p.validate(&err)) throw Error("send: " + err);
  const size_t c = to.find(':');
  const std::string kind = to.substr(0, c);
  if (c == std::string::npos || (kind != "udp" && kind != "slimevr"))
    throw Error("--to " + to + ": expected udp:HOST:PORT or slimevr:HOST:PORT");
  const bool slime = kind == "slimevr";
  if (slime && !rec.calibrated)
    throw Error(
        "--to slimevr: needs a calibrated recording (emulated trackers are mounted along the "
        "bones)");
  const net::Endpoint dest = net::parse_endpoint(to.substr(c + 1), "--to");
  std::vector<net::UdpSocket> sockets;
  sockets.emplace_back();
  if (slime) {  // six trackers, each with its own address, each greeted by the server
    sockets.clear();
    for (int i = 0; i < kImus; ++i) {
      sockets.emplace_back(0, "0.0.0.0");
      const std::array<std::uint8_t, 6> mac = {0x02, 0x50, 0x53, 0x50, 0x00, std::uint8_t(i)};
      const auto hs = slimevr_handshake(0, mac);
      std::uint8_t buf[64];
      bool answered = false;
      for (int k = 0; k < 50 && !answered && !(stop && *stop); ++k) {
        sockets.back().send(hs.data(), hs.size(), dest);
        answered = sockets.back().receive(buf, sizeof buf, 0.1) > 0 && buf[0] == 3;
      }
      if (!answered)
        throw Error("--to " + to + ": no SlimeVR server answered the handshake of tracker " +
                    std::to_string(i));
    }
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(p.lead_in_s));
  std::mt19937 rng(p.seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> queue;
  SendSummary s;
  const long len = long(rec.frames.size());
  const long n = p.max_frames > 0 ? std::min<long>(p.max_frames, len * p.repeat) : len * p.repeat;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  long order = 0;
  std::int64_t number = 1;
  auto enqueue = [&](double t_rec, int socket, std::vector<std::uint8_t> bytes) {
    ++s.datagrams;
    if (u(rng) < p.loss) {
      ++s.lost;
      return;
    }
    queue.push(
        {(t_rec + u(rng) * p.jitter_ms / 1000) / p.speed, order++, socket, std::move(bytes)});
  };
  auto flush_until = [&](double wall) {
    while (!queue.empty() && queue.top().due <= wall) {
      const double wait = queue.top().due - elapsed();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
      sockets[size_t(queue.top().socket)].send(queue.top().bytes.data(), queue.top().bytes.size(),
                                               dest);
      queue.pop();
    }
  };
  for (long t = 0; t < n && !(stop && *stop); ++t) {
    const double t_rec = double(t) / rec.fps;
    SensorSample x[kImus];
    recording_samples(rec, t % len, t_rec, x);
    std::vector<SensorSample> keep;
    for (int i = 0; i < kImus; ++i) {
      bool dropped = false;
      for (const DropSpec& d : p.drops) dropped |= d.site == i && t_rec >= d.t0 && t_rec < d.t1;
      if (dropped)
        ++s.dropped_samples;
      else
        keep.push_back(x[i]);
    }
    for (size_t k = 0; k < keep.size();) {
      const int count = p.per_sample || slime ? 1 : int(keep.size());
      std::vector<std::uint8_t> bytes;
      if (slime) {
        const SensorSample& y = keep[k];
        bytes = slimevr_rotation_acceleration(number++, 0, y.q,
                                              y.q.toRotationMatrix().transpose() * y.acc);
      } else {
        bytes.resize(kNativeMaxBytes);
        bytes.resize(encode_native(&keep[k], count, std::uint32_t(order), bytes.data()));
      }
      enqueue(t_rec, slime ? keep[k].device : 0, std::move(bytes));
      k += size_t(count);
    }
    flush_until(t_rec / p.speed);
    ++s.frames;
  }
  flush_until(1e300);
  s.seconds = elapsed();
  return s;
}

}  // namespace psp::live
