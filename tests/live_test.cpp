// Live capture (docs/live.md): protocols, the frame assembler, VMC/OSC, WebSocket, SlimeVR, live
// calibration and the loopback end-to-end test against offline tracking.
#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include "core/error.h"
#include "core/text_reader.h"
#include "eval/motion_diff.h"
#include "io/imu_recording.h"
#include "io/smpl_npz.h"
#include "live/frame_assembler.h"
#include "live/live_calibration.h"
#include "live/live_loop.h"
#include "live/native_protocol.h"
#include "live/osc.h"
#include "live/sender.h"
#include "live/sensor_assign.h"
#include "live/slimevr.h"
#include "live/vmc.h"
#include "live/websocket.h"
#include "pipeline/offline.h"
#include "test_util.h"

// counts heap allocations while armed (the live per-frame path must make none): malloc itself is
// interposed, so Eigen's buffers and MuJoCo's count as well as operator new's (glibc's __libc_*)
static std::atomic<bool> g_count_allocs{false};
static std::atomic<long> g_allocs{0};
#ifndef PSP_SANITIZE  // AddressSanitizer owns malloc: interposing it as well crashes (the two tests
                      // skip)
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void* malloc(size_t n) {
  if (g_count_allocs) ++g_allocs;
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  if (g_count_allocs) ++g_allocs;
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  if (g_count_allocs) ++g_allocs;
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  if (g_count_allocs) ++g_allocs;
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  if (g_count_allocs) ++g_allocs;
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
void* aligned_alloc(size_t a, size_t n) {
  if (g_count_allocs) ++g_allocs;
  return __libc_memalign(a, n);
}
}
#endif

namespace psp::live {
namespace {

constexpr double kDeg = M_PI / 180;
const std::string kSample = std::string(PSP_SOURCE_DIR) + "/samples/demo_child.npz";
const std::string kModels = std::string(PSP_SOURCE_DIR) + "/models";

SensorSample sample(int device, double t, const Quat& q) {
  SensorSample s;
  s.device = device, s.t_s = t, s.q = q, s.acc = Vec3(0.1 * device, 0, 0), s.gyro = Vec3(0, 1, 0);
  return s;
}

// ---------------------------------------------------------------- native protocol
TEST(NativeProtocol, RoundTripsSamples) {
  SensorSample in[3] = {sample(0, 1.5, Quat(so3_exp(Vec3(0.1, 0.2, 0.3)))),
                        sample(7, 1.5, Quat::Identity()),
                        sample(255, 2.25, Quat(so3_exp(Vec3(-1, 0, 2))))};
  in[1].acc_kind = AccKind::free_i, in[1].has_gyro = false, in[2].calibrated = true;
  std::uint8_t buf[kNativeMaxBytes];
  const std::size_t n = encode_native(in, 3, 42, buf);
  EXPECT_EQ(n, kNativeHeaderBytes + 3 * kNativeSampleBytes);
  SensorSample out[kNativeMaxSamples];
  int count = 0;
  std::uint32_t seq = 0;
  ASSERT_EQ(decode_native(buf, n, out, &count, &seq), DecodeStatus::ok);
  EXPECT_EQ(count, 3);
  EXPECT_EQ(seq, 42u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(out[i].device, in[i].device);
    EXPECT_DOUBLE_EQ(out[i].t_s, in[i].t_s);
    EXPECT_LT(quat_angle(out[i].q, in[i].q), 1e-6);
    EXPECT_LT((out[i].acc - in[i].acc).norm(), 1e-6);
    EXPECT_EQ(out[i].acc_kind, in[i].acc_kind);
    EXPECT_EQ(out[i].has_gyro, in[i].has_gyro);
    EXPECT_EQ(out[i].calibrated, in[i].calibrated);
  }
}

TEST(NativeProtocol, RefusesMalformedDatagrams) {
  SensorSample in = sample(1, 0, Quat::Identity());
  std::uint8_t buf[kNativeMaxBytes];
  const std::size_t n = encode_native(&in, 1, 0, buf);
  SensorSample out[kNativeMaxSamples];
  int count = 0;
  std::uint32_t seq;
  EXPECT_EQ(decode_native(buf, n - 1, out, &count, &seq), DecodeStatus::bad_size);
  EXPECT_EQ(decode_native(buf, 5, out, &count, &seq), DecodeStatus::bad_size);
  std::uint8_t bad[kNativeMaxBytes];
  std::memcpy(bad, buf, n);
  bad[0] = 'X';
  EXPECT_EQ(decode_native(bad, n, out, &count, &seq), DecodeStatus::bad_magic);
  std::memcpy(bad, buf, n);
  bad[4] = 9;
  EXPECT_EQ(decode_native(bad, n, out, &count, &seq), DecodeStatus::bad_version);
  in.q = Quat(2, 0, 0, 0);  // not a unit quaternion
  encode_native(&in, 1, 0, bad);
  EXPECT_EQ(decode_native(bad, n, out, &count, &seq), DecodeStatus::bad_sample);
  EXPECT_EQ(count, 0);
  std::mt19937 rng(5);  // random bytes never crash and never decode
  for (int k = 0; k < 2000; ++k) {
    std::uint8_t junk[200];
    const size_t len = rng() % sizeof junk;
    for (size_t i = 0; i < len; ++i) junk[i] = std::uint8_t(rng());
    EXPECT_NE(decode_native(junk, len, out, &count, &seq), DecodeStatus::ok);
  }
}

// ---------------------------------------------------------------- frame assembler
struct NamedDevices : SensorSource {  // device names only (for assembler_bind)
  bool poll(double, std::vector<SensorSample>&) override { return false; }
  int device_count() const override { return 8; }
  std::string device_name(int d) const override { return std::to_string(d); }
  std::string describe() const override { return "names"; }
};

TEST(FrameAssembler, EmitsCompleteFramesHoldsMissingAndMarksLost) {
  AssemblerParams p;
  p.max_hold_frames = 3;
  AssemblerState s;
  NamedDevices names;
  SensorMap map;
  map.device = {"5", "4", "3", "2", "1", "0"};  // a permutation: site i is device 5 - i
  assembler_bind(s, map, names);
  AssembledFrame f;
  std::vector<AssembledFrame> got;
  const double dt = 1 / 60.0;
  for (int k = 0; k < 20; ++k) {
    for (int d = 0; d < 6; ++d) {
      if (d == 2 && k >= 5 && k < 15) continue;  // device 2 (site 3) drops out for 10 frames
      SensorSample x =
          sample(d, k * dt, Quat(so3_exp(Vec3(0, 0.5 * k * dt, 0))));  // turning at 0.5 rad/s
      x.gyro = Vec3(0, 0.5, 0);
      assembler_push(p, s, x);
    }
    while (assembler_next(p, s, f)) got.push_back(f);
  }
  ASSERT_GE(got.size(), 18u);
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].index, long(k));
    EXPECT_NEAR(got[k].t_s, k * dt, 1e-9);
    for (int i = 0; i < 6; ++i) {
      const int expect = (i != 3 || k < 5 || k >= 15) ? kFresh : (k < 8 ? kHeld : kLost);
      EXPECT_EQ(got[k].flag[size_t(i)], expect) << "frame " << k << " site " << i;
    }
    // site i reads device 5 - i: its acceleration says which device it was
    EXPECT_NEAR(got[k].raw.acc_s[0].x(), 0.5, 1e-12);
  }
  // held frames extrapolate the turn with the last angular velocity: still on the true orientation
  EXPECT_LT(geodesic_angle(got[7].raw.R_is[3], so3_exp(Vec3(0, 0.5 * 7 * dt, 0))), 1e-6);
  EXPECT_TRUE(got[10].raw.acc_s[3].isZero());  // lost: no acceleration
  EXPECT_EQ(s.site[3].stats.held, 3);
  EXPECT_EQ(s.site[3].stats.lost, 7);
}

TEST(FrameAssembler, ReorderedSamplesWithinTheLagAreUsedLateOnesCounted) {
  AssemblerParams p;
  AssemblerState s;
  NamedDevices names;
  assembler_bind(s, SensorMap{}, names);
  const double dt = 1 / 60.0;
  std::vector<SensorSample> all;
  for (int k = 0; k < 30; ++k)
    for (int d = 0; d < 6; ++d) all.push_back(sample(d, k * dt, Quat::Identity()));
  std::mt19937 rng(3);
  for (size_t i = 0; i + 1 < all.size();
       i += 2)  // swap neighbours: reordering within a frame or across one
    if (rng() % 2) std::swap(all[i], all[i + 1]);
  AssembledFrame f;
  long frames = 0, held = 0;
  for (const auto& x : all) {
    assembler_push(p, s, x);
    while (assembler_next(p, s, f)) {
      ++frames;
      for (auto fl : f.flag) held += fl != kFresh;
    }
  }
  EXPECT_GE(frames, 29);
  EXPECT_EQ(held, 0);
  assembler_push(p, s, sample(0, 2 * dt, Quat::Identity()));  // for a frame long emitted
  EXPECT_EQ(s.late, 1);
  assembler_push(p, s, sample(9, 31 * dt, Quat::Identity()));  // device 9 is not mapped
  EXPECT_EQ(s.unmapped, 1);
}

// Issue 16: one datagram with an epoch-nanosecond time (1.5e17 s) overflowed the skip-ahead and
// hung psp live for good. Absurd times are refused, a stray jump is dropped, a persistent one
// restarts the stream; every assembler_next call returns and the stream goes on.
TEST(FrameAssembler, AbsurdSampleTimesCannotStallTheStream) {
  AssemblerParams p;
  AssemblerState s;
  NamedDevices names;
  assembler_bind(s, SensorMap{}, names);
  const double dt = 1 / 60.0;
  AssembledFrame f;
  long frames = 0;
  auto run = [&](int k0, int k1, double offset) {
    for (int k = k0; k < k1; ++k) {
      for (int d = 0; d < 6; ++d)
        assembler_push(p, s, sample(d, offset + k * dt, Quat::Identity()));
      for (int calls = 0; assembler_next(p, s, f); ++calls) {
        ASSERT_LT(calls, 64) << "assembler_next does not stop";
        ++frames;
      }
    }
  };
  run(0, 30, 0);
  const long before = frames;
  for (double bad : {1.5e17, -1.5e17, 1e13, std::nan(""), HUGE_VAL}) {
    assembler_push(p, s, sample(3, bad, Quat::Identity()));
    for (int calls = 0; assembler_next(p, s, f); ++calls) ASSERT_LT(calls, 64);
  }
  assembler_push(p, s, sample(3, 5e9, Quat::Identity()));  // seconds, but far ahead: a stray
  EXPECT_EQ(s.bad_time, 6);
  run(30, 60, 0);  // the stream is unharmed
  EXPECT_GE(frames - before, 29);
  EXPECT_GE(f.t_s, 58 * dt);
  // a sender whose clock really jumped (a restart with epoch seconds) is followed after kRing
  // samples
  const long at_jump = frames;
  run(0, 40, 1.7e9);
  EXPECT_GE(frames - at_jump, 20);
  EXPECT_GT(f.t_s, 1.7e9);
}

TEST(FrameAssembler, DerivesAngularVelocityWhenTheSensorSendsNone) {
  AssemblerParams p;
  AssemblerState s;
  NamedDevices names;
  assembler_bind(s, SensorMap{}, names);
  const Vec3 w(0.3, -1.2, 0.5);  // rad/s, sensor frame
  AssembledFrame f;
  for (int k = 0; k < 10; ++k)
    for (int d = 0; d < 6; ++d) {
      SensorSample x = sample(d, k / 60.0, Quat(so3_exp(w * (k / 60.0))));
      x.has_gyro = false;
      x.gyro = Vec3::Constant(99);
      assembler_push(p, s, x);
    }
  int n = 0;
  while (assembler_next(p, s, f))
    if (++n > 2) EXPECT_LT((f.raw.gyro_s[2] - w).norm(), 1e-6);
  EXPECT_GT(n, 5);
}

TEST(SensorMap, LoadsSavesAndNamesErrors) {
  const std::string dir = ::testing::TempDir();
  SensorMap m;
  m.device = {"a", "b", "c", "d", "e", "f"};
  save_sensor_map(dir + "/map.json", m);
  EXPECT_EQ(load_sensor_map(dir + "/map.json").device, m.device);
  write_text_file(
      dir + "/bad.json",
      R"({"left_forearm":"0","right_forearm":"0","left_lower_leg":"2","right_lower_leg":"3","head":"4","pelvis":"5"})");
  EXPECT_THROW(
      {
        try {
          load_sensor_map(dir + "/bad.json");
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("right_forearm: device 0 is already left_forearm"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      Error);
  write_text_file(dir + "/bad2.json", R"({"left_arm":"0"})");
  EXPECT_THROW(load_sensor_map(dir + "/bad2.json"), Error);
}

// ---------------------------------------------------------------- OSC / VMC
TEST(Osc, WritesAndParsesBundles) {
  std::uint8_t buf[512];
  OscWriter w(buf, sizeof buf);
  w.begin_bundle();
  w.begin_message("/a/b", "isf");
  w.add_int(-7), w.add_string("hello"), w.add_float(2.5f);
  w.end_message();
  w.begin_message("/c", "");
  w.end_message();
  ASSERT_FALSE(w.overflow());
  EXPECT_EQ(w.size() % 4, 0u);
  const auto msgs = parse_osc(w.data(), w.size());
  ASSERT_EQ(msgs.size(), 2u);
  EXPECT_EQ(msgs[0].address, "/a/b");
  EXPECT_EQ(msgs[0].types, "isf");
  EXPECT_EQ(std::get<std::int32_t>(msgs[0].args[0]), -7);
  EXPECT_EQ(std::get<std::string>(msgs[0].args[1]), "hello");
  EXPECT_EQ(std::get<float>(msgs[0].args[2]), 2.5f);
  EXPECT_EQ(msgs[1].address, "/c");
  OscWriter tiny(buf, 20);  // overflow is reported, not written past the buffer
  tiny.begin_bundle();
  tiny.begin_message("/long/address/here", "f");
  EXPECT_TRUE(tiny.overflow());
  EXPECT_THROW(parse_osc(buf, 3), Error);
}

TEST(Vmc, ReceiverDecodesBonesTypesAndHandedness) {
  const body::BodyShape shape = body::template_body();
  std::array<Mat3, body::kNumJoints> pose;
  pose.fill(Mat3::Identity());
  pose[16] = axis_rotation(2, 1.0);  // left shoulder: raise the left arm (about +z, forward)
  pose[0] = axis_rotation(1, 0.5);   // the body turned to its left
  std::uint8_t buf[4096];
  OscWriter w(buf, sizeof buf);
  std::vector<OscMessage> msgs;
  for (int part = 0; part < kVmcBundles; ++part) {  // each bundle fits one Ethernet / Wi-Fi frame
    encode_vmc(shape, VmcFrame{1.25, &pose, Vec3(0.3, 0.9, -0.2), true}, part, w);
    ASSERT_FALSE(w.overflow());
    EXPECT_LT(w.size(), 1400u)
        << "part " << part;  // it was one 1,844-byte bundle, fragmented on a 1500-byte MTU
    const auto m = parse_osc(w.data(), w.size());
    msgs.insert(msgs.end(), m.begin(), m.end());
  }
  ASSERT_EQ(msgs.size(), 3u + kVmcBones);
  EXPECT_EQ(msgs[0].address, "/VMC/Ext/OK");
  EXPECT_EQ(std::get<std::int32_t>(msgs[0].args[0]), 1);
  EXPECT_EQ(msgs[1].address, "/VMC/Ext/T");
  EXPECT_FLOAT_EQ(std::get<float>(msgs[1].args[0]), 1.25f);
  EXPECT_EQ(msgs[2].address, "/VMC/Ext/Root/Pos");
  std::map<std::string, std::vector<float>> bones;
  for (size_t i = 3; i < msgs.size(); ++i) {
    EXPECT_EQ(msgs[i].address, "/VMC/Ext/Bone/Pos");
    EXPECT_EQ(msgs[i].types, "sfffffff");
    std::vector<float> v;
    for (size_t k = 1; k < 8; ++k) v.push_back(std::get<float>(msgs[i].args[k]));
    bones[std::get<std::string>(msgs[i].args[0])] = v;
  }
  for (const char* name : {"Hips", "Spine", "Chest", "UpperChest", "Neck", "Head", "LeftUpperArm",
                           "RightHand", "LeftToes"})
    EXPECT_TRUE(bones.count(name)) << name;
  EXPECT_EQ(bones.size(), size_t(kVmcBones));
  // Unity is left-handed with x to the right: the pelvis at model x = +0.3 (left) is at Unity x =
  // -0.3
  EXPECT_NEAR(bones["Hips"][0], -0.3, 1e-6);
  EXPECT_NEAR(bones["Hips"][2], -0.2, 1e-6);
  // the left arm (Unity -x) raised: its rotation takes -x upward (Unity quaternion math, x y z w)
  const auto& q = bones["LeftUpperArm"];
  const Quat qu(q[6], q[3], q[4], q[5]);
  const Vec3 arm = qu * Vec3(-1, 0, 0);
  EXPECT_GT(arm.y(), 0.8);
  // the left upper arm's rest offset points to Unity -x (the avatar's left)
  EXPECT_LT(bones["LeftUpperArm"][0], -0.05);
  // turning left (about +y in the right-handed model) is a turn to the left in Unity too: forward
  // +z goes to the avatar's left, Unity -x
  const auto& h = bones["Hips"];
  EXPECT_LT((Quat(h[6], h[3], h[4], h[5]) * Vec3(0, 0, 1)).x(), -0.4);
}

// ---------------------------------------------------------------- WebSocket
TEST(WebSocket, Rfc6455HandshakeVectorAndSha1) {
  EXPECT_EQ(websocket_accept_key("dGhlIHNhbXBsZSBub25jZQ=="),
            "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");  // RFC 6455 1.3
  const auto h = sha1("abc");
  EXPECT_EQ(base64(h.data(), h.size()), "qZk+NkcGgWq6PiVxeFDCbJzQ2J0=");
}

TEST(WebSocket, HandshakeParserFindsTheKeyInAnyCaseAndNeedsTheBlankLine) {
  EXPECT_EQ(parse_ws_handshake("GET / HTTP/1.1\r\nsec-websocket-key: abc").status,
            WsHandshake::incomplete);
  const WsHandshake h =
      parse_ws_handshake("GET / HTTP/1.1\r\nSEC-WEBSOCKET-KEY:  aB+c= \t\r\nX: y\r\n\r\nrest");
  ASSERT_EQ(h.status, WsHandshake::ok);
  EXPECT_EQ(h.key, "aB+c=");  // the value keeps its case: it goes into the SHA-1
  EXPECT_EQ(h.used,
            std::string("GET / HTTP/1.1\r\nSEC-WEBSOCKET-KEY:  aB+c= \t\r\nX: y\r\n\r\n").size());
  EXPECT_EQ(parse_ws_handshake("GET / HTTP/1.1\r\nHost: x\r\n\r\n").status, WsHandshake::no_key);
  // a key header that is the last line before the blank one
  EXPECT_EQ(parse_ws_handshake("GET /\r\nSec-WebSocket-Key: k\r\n\r\n").key, "k");
}

TEST(WebSocket, FrameParserUnmasksAndBoundsThePayload) {
  // RFC 6455 section 5.7: a masked "Hello" text frame
  const std::string hello("\x81\x85\x37\xfa\x21\x3d\x7f\x9f\x4d\x51\x58", 11);
  for (size_t n = 0; n < hello.size(); ++n)
    EXPECT_EQ(parse_ws_frame(hello.substr(0, n)).status, WsFrame::incomplete);
  const WsFrame f = parse_ws_frame(hello + "next");
  ASSERT_EQ(f.status, WsFrame::ok);
  EXPECT_EQ(f.opcode, 1);
  EXPECT_EQ(f.payload, "Hello");
  EXPECT_EQ(f.used, 11u);
  // a 64-bit length beyond the bound is refused before any payload arrives
  const std::string huge("\x89\xff\x00\x00\x00\x01\x00\x00\x00\x00", 10);
  EXPECT_EQ(parse_ws_frame(huge).status, WsFrame::too_large);
  const std::string ping126 =
      std::string("\x89\x7e\x01\x00", 4) + std::string(256, 'p');  // 16-bit length
  const WsFrame p = parse_ws_frame(ping126);
  ASSERT_EQ(p.status, WsFrame::ok);
  EXPECT_EQ(p.opcode, 9);
  EXPECT_EQ(p.payload.size(), 256u);
}

// Issue 16: ten half-open connections (no handshake) locked the viewer out of an 8-slot server
TEST(WebSocket, HalfOpenConnectionsCannotLockAViewerOut) {
  WebSocketServer ws(0);
  ws.set_greeting("{\"type\":\"skeleton\"}");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(ws.port()));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  std::vector<int> idle;
  for (int i = 0; i < 40; ++i) {  // more than the slots, none ever sends a byte
    idle.push_back(socket(AF_INET, SOCK_STREAM, 0));
    ASSERT_EQ(connect(idle.back(), reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ws.service();
  }
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string req =
      "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
  ASSERT_EQ(send(fd, req.data(), req.size(), 0), ssize_t(req.size()));
  for (int k = 0; k < 200 && ws.clients() == 0; ++k)
    ws.service(), std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(ws.clients(), 1);
  // and the idle ones are closed once their handshake time is over
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  ws.service();
  char b;
  int closed = 0;
  for (int s : idle) closed += recv(s, &b, 1, MSG_DONTWAIT) == 0, close(s);
  EXPECT_EQ(closed, 40);
  EXPECT_EQ(ws.clients(), 1);
  close(fd);
}

TEST(WebSocket, ClientGetsGreetingThenFrames) {
  WebSocketServer ws(0);
  ws.set_greeting("{\"type\":\"skeleton\"}");
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(ws.port()));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string req =
      "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
  ASSERT_EQ(send(fd, req.data(), req.size(), 0), ssize_t(req.size()));
  std::string got;
  for (int k = 0; k < 200 && ws.clients() == 0; ++k)
    ws.service(), std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(ws.clients(), 1);
  ws.broadcast("{\"type\":\"frame\"}", 16);
  char buf[1024];
  for (int k = 0; k < 100 && got.find("frame") == std::string::npos; ++k) {
    const ssize_t r = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (r > 0) got.append(buf, size_t(r));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_NE(got.find("101 Switching Protocols"), std::string::npos);
  EXPECT_NE(got.find("s3pPLMBiTxaQ9kYGzzhZRbK+xOo="), std::string::npos);
  const size_t g = got.find("\r\n\r\n") + 4;
  ASSERT_LT(g + 2, got.size());
  EXPECT_EQ(std::uint8_t(got[g]), 0x81);  // FIN + text
  EXPECT_EQ(got.substr(g + 2, 19), "{\"type\":\"skeleton\"}");
  EXPECT_NE(got.find("{\"type\":\"frame\"}"), std::string::npos);
  close(fd);
  for (int k = 0; k < 50 && ws.clients() > 0; ++k)
    ws.service(), std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(ws.clients(), 0);
}

// ---------------------------------------------------------------- SlimeVR
TEST(SlimeVr, ParsesDocumentedPackets) {
  SlimeEvent ev[8];
  const std::array<std::uint8_t, 6> mac = {1, 2, 3, 4, 5, 6};
  auto hs = slimevr_handshake(0, mac, "fw-1");
  ASSERT_EQ(parse_slimevr(hs.data(), hs.size(), ev, 8), 1);
  EXPECT_EQ(ev[0].kind, SlimeEvent::handshake);
  EXPECT_EQ(ev[0].mac, mac);
  const Quat q(so3_exp(Vec3(0.4, -0.2, 1.0)));
  auto ra = slimevr_rotation_acceleration(7, 2, q, Vec3(1.5, -9.0, 0.25));
  ASSERT_EQ(ra.size(), 12u + 1 + 8 + 6);  // header, sensor, 4 x i16, 3 x i16
  ASSERT_EQ(parse_slimevr(ra.data(), ra.size(), ev, 8), 1);
  EXPECT_EQ(ev[0].kind, SlimeEvent::rotation_acceleration);
  EXPECT_EQ(ev[0].sensor, 2);
  EXPECT_EQ(ev[0].number, 7);
  EXPECT_LT(quat_angle(ev[0].q.normalized(), q), 2e-4);         // Q15
  EXPECT_LT((ev[0].acc - Vec3(1.5, -9.0, 0.25)).norm(), 0.01);  // 1/128 m/s^2
  auto rd = slimevr_rotation_data(8, 1, q);
  ASSERT_EQ(parse_slimevr(rd.data(), rd.size(), ev, 8), 1);
  EXPECT_EQ(ev[0].kind, SlimeEvent::rotation);
  EXPECT_LT(quat_angle(ev[0].q, q), 1e-6);
  auto ac = slimevr_acceleration(9, 1, Vec3(0, 1, 2));
  ASSERT_EQ(parse_slimevr(ac.data(), ac.size(), ev, 8), 1);
  EXPECT_EQ(ev[0].kind, SlimeEvent::acceleration);
  EXPECT_EQ(ev[0].sensor, 1);
  // a bundle (type 100) of two packets without numbers
  std::vector<std::uint8_t> b = {0, 0, 0, 100, 0, 0, 0, 0, 0, 0, 0, 10};
  for (const auto* p : {&ra, &rd}) {
    const size_t len = p->size() - 8;  // drop the packet number
    b.push_back(std::uint8_t(len >> 8)), b.push_back(std::uint8_t(len));
    b.insert(b.end(), p->begin(), p->begin() + 4);
    b.insert(b.end(), p->begin() + 12, p->end());
  }
  ASSERT_EQ(parse_slimevr(b.data(), b.size(), ev, 8), 2);
  EXPECT_EQ(ev[0].kind, SlimeEvent::rotation_acceleration);
  EXPECT_EQ(ev[1].kind, SlimeEvent::rotation);
  // heartbeat / battery: well-formed, ignored
  std::vector<std::uint8_t> batt = {0, 0, 0, 12, 0, 0, 0, 0, 0, 0, 0, 1, 0x40, 0x80, 0, 0};
  ASSERT_EQ(parse_slimevr(batt.data(), batt.size(), ev, 8), 1);
  EXPECT_EQ(ev[0].kind, SlimeEvent::ignored);
}

// Issue 16: spoofed handshakes grew the tracker table without limit (keyed by ip:port) and real
// trackers came back under stale identities with 0 frames. Trackers are keyed by MAC, the table
// is bounded, and a tracker reconnecting from a new port keeps its device.
TEST(SlimeVr, SpoofedHandshakesCannotDisplaceARealTracker) {
  SlimeVrSource src(0);
  const net::Endpoint server =
      net::parse_endpoint("127.0.0.1:" + std::to_string(src.port()), "test");
  std::vector<SensorSample> got;
  auto real = std::make_unique<net::UdpSocket>(0, "127.0.0.1");
  const std::array<std::uint8_t, 6> mac = {0x12, 0x34, 0x56, 0, 0, 7};
  auto hs = slimevr_handshake(0, mac);
  real->send(hs.data(), hs.size(), server);
  src.poll(0.1, got);
  std::int64_t number = 1;
  auto send_rotations = [&](int k) {
    for (int i = 0; i < k; ++i) {
      auto p = slimevr_rotation_acceleration(number++, 0, Quat::Identity(), Vec3::Zero());
      real->send(p.data(), p.size(), server);
    }
  };
  send_rotations(3);
  for (int k = 0; k < 10 && got.size() < 3; ++k) src.poll(0.05, got);
  ASSERT_EQ(got.size(), 3u);
  const int device = got[0].device;
  EXPECT_EQ(src.device_name(device), "12:34:56:00:00:07/0");
  std::mt19937 rng(4);
  for (int round = 0; round < 3; ++round) {  // 300 spoofers, 100 at a time, each from its own port
    std::vector<std::unique_ptr<net::UdpSocket>> spoof;
    for (int i = 0; i < 100; ++i) {
      spoof.push_back(std::make_unique<net::UdpSocket>(0, "127.0.0.1"));
      const auto h = slimevr_handshake(0, {0xde, 0xad, std::uint8_t(rng()), std::uint8_t(rng()),
                                           std::uint8_t(rng()), std::uint8_t(rng())});
      spoof.back()->send(h.data(), h.size(), server);
    }
    for (int k = 0; k < 20; ++k) src.poll(0.01, got);
    send_rotations(1);  // the real tracker goes on
  }
  EXPECT_LE(src.live_trackers(), 64);
  EXPECT_GT(src.refused_handshakes(), 200);
  EXPECT_LE(src.device_count(), 256);
  got.clear();
  send_rotations(3);
  for (int k = 0; k < 10 && got.size() < 3; ++k) src.poll(0.05, got);
  ASSERT_GE(got.size(), 3u);
  EXPECT_EQ(got.back().device, device);
  // the tracker reboots and comes back from another port: same device, same name
  real = std::make_unique<net::UdpSocket>(0, "127.0.0.1");
  real->send(hs.data(), hs.size(), server);
  src.poll(0.1, got);
  got.clear();
  number = 1;
  send_rotations(3);
  for (int k = 0; k < 10 && got.size() < 3; ++k) src.poll(0.05, got);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].device, device);
}

// Issue 16: the sources listen on every interface (sensors are on Wi-Fi); --allow keeps the
// rest of the network out, and the banner says where they listen and whom they accept
TEST(Udp, AllowListDropsOtherSenders) {
  const net::AllowList l = net::AllowList::parse("192.168.1.0/24,10.0.0.7", "--allow");
  EXPECT_EQ(l.describe(), "192.168.1.0/24, 10.0.0.7/32");
  EXPECT_TRUE(l.allows(net::parse_endpoint("192.168.1.77:1", "t")));
  EXPECT_FALSE(l.allows(net::parse_endpoint("192.168.2.77:1", "t")));
  EXPECT_FALSE(l.allows(net::parse_endpoint("10.0.0.8:1", "t")));
  EXPECT_THROW(net::AllowList::parse("192.168.1.0/33", "--allow"), Error);
  EXPECT_THROW(net::AllowList::parse("nothost/8", "--allow"), Error);
  EXPECT_THROW(net::AllowList::parse(",", "--allow"), Error);
  NativeUdpSource src(0);
  EXPECT_NE(src.describe().find("0.0.0.0:" + std::to_string(src.port()) +
                                " (every interface), senders: everyone"),
            std::string::npos);
  src.set_allow(l);  // loopback is not in the list
  net::UdpSocket out(0, "127.0.0.1");
  SensorSample x;
  x.q = Quat::Identity();
  std::uint8_t buf[256];
  const size_t n = encode_native(&x, 1, 0, buf);
  const net::Endpoint to = net::parse_endpoint("127.0.0.1:" + std::to_string(src.port()), "t");
  for (int i = 0; i < 5; ++i) out.send(buf, n, to);
  std::vector<SensorSample> got;
  for (int k = 0; k < 5; ++k) src.poll(0.05, got);
  EXPECT_TRUE(got.empty());
  EXPECT_EQ(src.refused(), 5);
  src.set_allow(net::AllowList::parse("127.0.0.0/8", "--allow"));
  out.send(buf, n, to);
  for (int k = 0; k < 10 && got.empty(); ++k) src.poll(0.05, got);
  EXPECT_EQ(got.size(), 1u);
}

TEST(SlimeVr, MalformedPacketsAreRefusedNeverCrash) {
  SlimeEvent ev[8];
  const auto ra = slimevr_rotation_acceleration(7, 0, Quat::Identity(), Vec3::Zero());
  for (size_t n = 0; n < ra.size(); ++n)
    EXPECT_EQ(parse_slimevr(ra.data(), n, ev, 8), -1) << n;  // every truncation
  auto zero_q = ra;
  std::fill(zero_q.begin() + 13, zero_q.begin() + 21, 0);  // quaternion (0,0,0,0)
  EXPECT_EQ(parse_slimevr(zero_q.data(), zero_q.size(), ev, 8), -1);
  std::mt19937 rng(11);
  for (int k = 0; k < 5000; ++k) {  // random bytes, random packet types with random payloads
    std::vector<std::uint8_t> junk(rng() % 80);
    for (auto& c : junk) c = std::uint8_t(rng());
    if (junk.size() >= 4 && k % 2)
      junk[0] = junk[1] = junk[2] = 0, junk[3] = std::uint8_t(rng() % 30);
    const int n = parse_slimevr(junk.data(), junk.size(), ev, 8);
    EXPECT_LE(n, 8);
  }
}

TEST(SlimeVr, SourceAnswersHandshakesAndDeliversSamples) {
  SlimeVrSource src(0);
  net::UdpSocket tracker(0, "127.0.0.1");
  const net::Endpoint server =
      net::parse_endpoint("127.0.0.1:" + std::to_string(src.port()), "test");
  std::vector<SensorSample> got;
  // before a handshake: ignored
  auto early = slimevr_rotation_acceleration(1, 0, Quat::Identity(), Vec3::Zero());
  tracker.send(early.data(), early.size(), server);
  src.poll(0.2, got);
  EXPECT_TRUE(got.empty());
  const auto hs = slimevr_handshake(0, {0xaa, 0xbb, 0xcc, 0, 0, 1});
  tracker.send(hs.data(), hs.size(), server);
  src.poll(0.2, got);
  std::uint8_t reply[64];
  const size_t n = tracker.receive(reply, sizeof reply, 1.0);
  ASSERT_EQ(n, 14u);
  EXPECT_EQ(reply[0], 3);
  EXPECT_EQ(std::string(reinterpret_cast<char*>(reply + 1), 12), "Hey OVR =D 5");
  ASSERT_EQ(src.device_count(), 1);
  EXPECT_EQ(src.device_name(0), "aa:bb:cc:00:00:01/0");
  const Quat q(so3_exp(Vec3(0, 0.7, 0)));
  for (std::int64_t k = 2; k < 6; ++k) {
    auto p = slimevr_rotation_acceleration(k, 0, q, Vec3(0, 0, 1));
    tracker.send(p.data(), p.size(), server);
  }
  auto old = slimevr_rotation_acceleration(3, 0, q, Vec3(0, 0, 1));  // an older number: dropped
  tracker.send(old.data(), old.size(), server);
  const std::uint8_t garbage[5] = {1, 2, 3, 4, 5};
  tracker.send(garbage, sizeof garbage, server);
  for (int k = 0; k < 20 && got.size() < 4; ++k) src.poll(0.05, got);
  src.poll(0.1, got);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].acc_kind, AccKind::free_s);
  EXPECT_FALSE(got[0].has_gyro);
  EXPECT_LT(quat_angle(got[0].q, q), 2e-4);
  EXPECT_EQ(src.stats().malformed, 1);
  EXPECT_EQ(src.late_packets(), 1);
  // sensor info is acknowledged, and a connected tracker hears a heartbeat at least every 0.5 s
  std::vector<std::uint8_t> info = {0, 0, 0, 15, 0, 0, 0, 0,
                                    0, 0, 0, 9,  1, 1, 5};  // sensor 1, status 1, type 5
  tracker.send(info.data(), info.size(), server);
  bool acked = false, heartbeat = false;
  for (int k = 0; k < 150 && !(acked && heartbeat); ++k) {
    src.poll(0.01, got);
    std::uint8_t in[64];
    const size_t m = tracker.receive(in, sizeof in, 0.005);
    if (m == 6 && in[3] == 15 && in[4] == 1 && in[5] == 1) acked = true;
    if (m == 12 && in[3] == 1) heartbeat = true;
  }
  EXPECT_TRUE(acked);
  EXPECT_TRUE(heartbeat);
  EXPECT_EQ(src.device_count(), 2);  // sensor 1 registered
}

// ---------------------------------------------------------------- calibration
// a raw stream with known world alignment and mountings: alignment, move, T-pose, then motion
std::vector<RawImuFrame> raw_session(const pipeline::Calibration& truth, std::mt19937& rng,
                                     double noise_deg) {
  std::normal_distribution<double> n(0, noise_deg * kDeg);
  ImuFrame still;
  still.R_mb.fill(Mat3::Identity()), still.acc_m.fill(Vec3::Zero()),
      still.gyro_m.fill(Vec3::Zero());
  std::vector<RawImuFrame> out;
  for (int t = 0; t < 240; ++t) {
    ImuFrame f = still;
    if (t >= 60 && t < 90)  // walking into the pose: every sensor swings
      for (auto& R : f.R_mb) R = so3_exp(Vec3(0.8, 0.3, -0.5) * std::sin((t - 60) / 30.0 * M_PI));
    RawImuFrame r = pipeline::raw_from_calibrated(truth, f);
    if (t < 60) r.R_is[kRootImu] = truth.R_mi[kRootImu].transpose();  // the reference held along M
    for (auto& R : r.R_is) R = R * so3_exp(Vec3(n(rng), n(rng), n(rng)));
    out.push_back(r);
  }
  return out;
}

TEST(LiveCalibration, RecoversKnownMountingsWithinTwoDegrees) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 5; ++trial) {
    pipeline::Calibration truth;
    truth.R_mi.fill(test::random_rotation(rng));
    for (auto& R : truth.R_sb) R = test::random_rotation(rng);
    const auto frames = raw_session(truth, rng, 0.5);
    LiveCalibrationParams p;
    LiveCalibrationState s = make_live_calibration(p);
    std::vector<std::string> messages = {s.last_message};
    for (const auto& f : frames)
      if (live_calibration_feed(p, s, f)) messages.push_back(s.last_message);
    ASSERT_EQ(s.phase, LiveCalibrationState::done) << messages.back();
    EXPECT_NE(messages[0].find("hold the pelvis sensor still"), std::string::npos);
    EXPECT_NE(messages[1].find("T-pose"), std::string::npos);
    for (int i = 0; i < kImus; ++i) {
      EXPECT_LT(geodesic_angle(s.result.R_sb[size_t(i)], truth.R_sb[size_t(i)]) / kDeg, 2.0)
          << "trial " << trial << " sensor " << i;
      EXPECT_LT(geodesic_angle(s.result.R_mi[size_t(i)], truth.R_mi[size_t(i)]) / kDeg, 2.0);
    }
  }
}

TEST(LiveCalibration, RetriesWithAReasonWhenGravityIsNotUp) {
  std::mt19937 rng(4);
  pipeline::Calibration truth;
  truth.R_mi.fill(test::random_rotation(rng));
  for (auto& R : truth.R_sb) R = test::random_rotation(rng);
  auto frames = raw_session(truth, rng, 0.1);
  for (int t = 0; t < 60; ++t)  // the reference held upside down during the alignment
    frames[size_t(t)].R_is[kRootImu] = truth.R_mi[0].transpose() * axis_rotation(2, M_PI);
  LiveCalibrationParams p;
  LiveCalibrationState s = make_live_calibration(p);
  std::string msg;  // every message, in order
  for (const auto& f : frames)
    if (live_calibration_feed(p, s, f)) msg += s.last_message + "\n";
  EXPECT_NE(s.phase, LiveCalibrationState::done);
  EXPECT_EQ(s.retries, 1);
  EXPECT_NE(msg.find("gravity points"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Redo the alignment"), std::string::npos) << msg;
}

TEST(LiveCalibration, HeadingResetRemovesPerSensorYawDrift) {
  std::mt19937 rng(8);
  pipeline::Calibration truth;
  for (auto& R : truth.R_mi) R = test::random_rotation(rng);  // 6-axis: one frame per sensor
  for (auto& R : truth.R_sb) R = test::random_rotation(rng);
  pipeline::Calibration drifted = truth;
  for (int i = 0; i < kImus; ++i)
    drifted.R_mi[size_t(i)] = axis_rotation(1, 0.2 * (i - 2.5)) * truth.R_mi[size_t(i)];
  ImuFrame tpose;
  tpose.R_mb.fill(Mat3::Identity()), tpose.acc_m.fill(Vec3::Zero()),
      tpose.gyro_m.fill(Vec3::Zero());
  const RawImuFrame raw = pipeline::raw_from_calibrated(truth, tpose);
  const double worst = pipeline::heading_reset(drifted, raw, false);
  EXPECT_NEAR(worst, 0.2 * 2.5 / kDeg, 1e-6);
  const Mat3 bend = so3_exp(Vec3(0.3, 1.1, -0.4));  // any later pose reads right again
  ImuFrame moved = tpose;
  moved.R_mb.fill(bend);
  const ImuFrame back =
      pipeline::apply_calibration(drifted, pipeline::raw_from_calibrated(truth, moved));
  for (int i = 0; i < kImus; ++i) EXPECT_LT(geodesic_angle(back.R_mb[size_t(i)], bend), 1e-9);
}

// ---------------------------------------------------------------- interactive assignment
struct ScriptedSensors
    : SensorSource {  // six devices; device perm[k] turns during the k-th 60 polls
  std::array<int, 6> perm{3, 0, 5, 1, 4, 2};
  int polls = 0;  // the script runs on poll counts, not wall time: a loaded machine changes nothing
  bool poll(double, std::vector<SensorSample>& out) override {
    const int k = polls / 60;
    if (k >= 6) return false;
    const double a = 1.5 * (polls % 60) / 59.0;  // 86 deg over the phase
    for (int d = 0; d < 6; ++d) {
      double angle = 0;
      for (int j = 0; j < 6; ++j)
        if (perm[size_t(j)] == d)
          angle = j < k ? 1.5 : j == k ? a : 0;  // turned sensors stay turned
      out.push_back(sample(d, polls / 60.0, Quat(axis_rotation(1, angle))));
    }
    ++polls;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return true;
  }
  int device_count() const override { return 6; }
  std::string device_name(int d) const override { return "dev" + std::to_string(d); }
  std::string describe() const override { return "scripted"; }
};

TEST(SensorAssign, EachSiteGetsTheSensorThatTurns) {
  ScriptedSensors src;
  AssignParams p;
  p.settle_s = 0.005;
  const SensorMap m = assign_sensors(src, p, nullptr);
  for (int k = 0; k < 6; ++k)
    EXPECT_EQ(m.device[size_t(k)], "dev" + std::to_string(src.perm[size_t(k)]));
}

// ---------------------------------------------------------------- end to end
pipeline::TrackerModel demo_model(const io::ImuRecording& rec) {
  pipeline::TrackerParams tp;
  return pipeline::TrackerModel(kModels, body::choose_body({}, io::recorded_wearer(rec)).body, tp);
}

// a recorded session: its motion and frame times
struct Session {
  body::Motion motion;
  std::vector<double> time_s;
};
Session read_session(const std::string& path) {
  Session s;
  io::SmplNpzInfo info;
  s.motion = io::read_smpl_npz_motion(path, {}, &info);
  s.time_s = info.time_s;
  return s;
}

TEST(LiveEndToEnd, LossyReorderedLoopbackMatchesOfflineOutsideTheGap) {
  const io::ImuRecording rec = io::read_imu_recording(kSample);
  const pipeline::TrackerModel model = demo_model(rec);
  const pipeline::TrackResult offline =
      pipeline::track_recording(model, rec, false, pipeline::StartPose::standing);

  NativeUdpSource src(0);
  const std::string dir = ::testing::TempDir();
  LiveParams p;
  p.status_period_s = 0;
  p.idle_stop_s = 1.0;
  p.record_prefix = dir + "/e2e";
  p.vmc = "127.0.0.1:" +
          std::to_string(
              net::UdpSocket(0, "127.0.0.1").port());  // nobody listens: sending must not fail
  LiveControl ctl;
  SendParams sp;
  sp.loss = 0.05, sp.jitter_ms = 25, sp.speed = 4, sp.drops = {{2, 3.0, 4.0}}, sp.seed = 7;
  SendSummary sent;
  std::thread sender(
      [&] { sent = send_recording(rec, "udp:127.0.0.1:" + std::to_string(src.port()), sp); });
  const LiveSummary s = run_live(model, src, SensorMap{}, std::nullopt, p, ctl);
  sender.join();

  EXPECT_GT(sent.lost, 100);            // 5 % of ~3,400 datagrams
  EXPECT_EQ(sent.dropped_samples, 60);  // 1 s of one sensor
  EXPECT_GE(s.frames, long(rec.frames.size()) - 3);
  EXPECT_EQ(s.nonfinite_out, 0);
  EXPECT_GE(s.site[2].lost, 50);  // the gap is flagged lost ...
  EXPECT_GT(s.held, 100);         // ... single losses held
  EXPECT_EQ(s.malformed, 0);
  EXPECT_GT(s.vmc_sent, s.frames - 2);
  const Session live = read_session(dir + "/e2e.npz");
  EXPECT_EQ(long(live.time_s.size()), s.frames);
  for (const Mat3& R : live.motion.R_local) ASSERT_TRUE(R.allFinite());
  const body::Motion& ref = offline.motion;
  // the stated tolerance (docs/live.md): outside the gap and the three seconds after it, the mean
  // joint rotation difference is below 0.35 deg and 95 % of frames are within 1 deg. The
  // fine-tuned estimator's LSTMs keep the lost second in their state for ~3 s (without physics
  // too): over 5-7 s the mean is 2.0-2.6 deg, over 7 s on 0.23 (session 8; the excluded second
  // after the gap was 1 s with the v1 / v2 networks)
  const eval::MotionDiff d = eval::diff_motions(live.motion, live.time_s, ref, {{3.0, 7.0}});
  std::printf(
      "[ live ] lossy loopback vs offline outside the gap and its recovery: mean %.3f deg, p95 "
      "%.3f deg (%ld frames)\n",
      d.mean_deg, d.p95_deg, d.frames);
  EXPECT_GT(d.frames, 300);
  EXPECT_LT(d.mean_deg, 0.35);
  EXPECT_LT(d.p95_deg, 1.0);
  const eval::MotionDiff gap = eval::diff_motions(
      live.motion, live.time_s, ref, {{0, 3.0}, {7.0, 1e9}});  // inside: it differs, but sanely
  EXPECT_GT(gap.mean_deg, d.mean_deg);
  EXPECT_LT(gap.mean_deg, 10);
}

TEST(LiveEndToEnd, ReplayEqualsOfflineTracking) {
  io::ImuRecording rec = io::read_imu_recording(kSample);
  rec.frames.resize(200);
  rec.gt_pose.resize(200), rec.gt_trans.resize(200);
  const pipeline::TrackerModel model = demo_model(rec);
  const pipeline::TrackResult offline =
      pipeline::track_recording(model, rec, false, pipeline::StartPose::standing);
  ReplayParams rp;
  rp.speed = 0;
  ReplaySource src(rec, rp);
  LiveParams p;
  p.status_period_s = 0;
  p.record_prefix = ::testing::TempDir() + "/replay";
  LiveControl ctl;
  const LiveSummary s = run_live(model, src, SensorMap{}, std::nullopt, p, ctl);
  EXPECT_EQ(s.frames, 200);
  const Session live = read_session(p.record_prefix + ".npz");
  const eval::MotionDiff d = eval::diff_motions(live.motion, live.time_s, offline.motion);
  EXPECT_EQ(d.frames, 200);
  EXPECT_LT(d.max_deg, 1e-3);  // float32 npz rounding only
  EXPECT_LT(d.root_max_cm, 1e-3);
  EXPECT_FALSE(std::filesystem::exists(p.record_prefix + ".journal"));  // ended: files written
}

// issue 16: a killed psp live lost its whole --record session. Now the journal it appends to is
// recovered by psp recover: a session killed with SIGKILL comes back as the offline tracking of
// the frames it had tracked (to the journal's float32 rounding).
TEST(LiveEndToEnd, AKilledSessionIsRecoveredFromItsJournal) {
  const std::string prefix = ::testing::TempDir() + "/killed";
  for (const char* ext : {".journal", ".npz", ".bvh", "_sensors.npz"})
    std::filesystem::remove(prefix + ext);
  const std::string pid_file = prefix + ".pid";
  const std::string cmd = std::string(PSP_BINARY) + " live --source replay:" + kSample +
                          " --record " + prefix + " > /dev/null 2>&1 & echo $! > " + pid_file;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  // wait for 2 s of frames in the journal (flushed every 60 frames), then kill it hard
  for (int k = 0; k < 300; ++k) {
    std::error_code ec;
    if (std::filesystem::file_size(prefix + ".journal", ec) > 60000 && !ec) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  long pid = 0;
  std::ifstream(pid_file) >> pid;
  ASSERT_GT(pid, 0);
  ::kill(pid_t(pid), SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const long n = recover_session(prefix);
  EXPECT_GE(n, 60);
  const Session got = read_session(prefix + ".npz");
  ASSERT_EQ(got.motion.n_frames(), n);
  io::ImuRecording rec = io::read_imu_recording(kSample);
  rec.frames.resize(size_t(n)), rec.gt_pose.resize(size_t(n)), rec.gt_trans.resize(size_t(n));
  pipeline::TrackerParams tp;  // what psp live runs by default: psp with physics on the wearer
  const pipeline::TrackerModel model(kModels, body::choose_body({}, io::recorded_wearer(rec)).body,
                                     tp);
  const pipeline::TrackResult offline =
      pipeline::track_recording(model, rec, false, pipeline::StartPose::standing);
  const eval::MotionDiff d = eval::diff_motions(got.motion, got.time_s, offline.motion);
  EXPECT_EQ(d.frames, n);
  EXPECT_LT(d.max_deg, 0.01);  // float32 quaternions in the journal
  EXPECT_LT(d.root_max_cm, 0.01);
  EXPECT_TRUE(std::filesystem::exists(prefix + ".bvh"));
  EXPECT_EQ(io::read_imu_recording(prefix + "_sensors.npz").frames.size(), size_t(n));
}

// a source that delivers its whole recording in one poll (a stalled receiver's backlog)
struct BacklogSource : SensorSource {
  io::ImuRecording rec;
  bool done = false;
  bool poll(double, std::vector<SensorSample>& out) override {
    if (done) return false;
    SensorSample x[kImus];
    for (long t = 0; t < long(rec.frames.size()); ++t) {
      recording_samples(rec, t, t / 60.0, x);
      out.insert(out.end(), x, x + kImus);
    }
    done = true;
    return true;
  }
  int device_count() const override { return 6; }
  std::string device_name(int d) const override { return std::to_string(d); }
  std::string describe() const override { return "backlog"; }
};

TEST(LiveEndToEnd, ABacklogOfManyFramesLosesNothing) {
  BacklogSource src;
  src.rec = io::read_imu_recording(kSample);
  src.rec.frames.resize(150);
  const pipeline::TrackerModel model = demo_model(src.rec);
  LiveParams p;
  p.status_period_s = 0;
  LiveControl ctl;
  const LiveSummary s = run_live(model, src, SensorMap{}, std::nullopt, p, ctl);
  EXPECT_EQ(s.frames, 150);
  EXPECT_EQ(s.held + s.lost, 0);  // the first version overran its rings here (16 samples per site)
}

// replay that arms the allocation counter once the loop is warm
struct CountingReplay : ReplaySource {
  using ReplaySource::ReplaySource;
  long armed_frames = 0;
  bool poll(double timeout_s, std::vector<SensorSample>& out) override {
    g_count_allocs = frames_sent() >= 100;
    armed_frames += g_count_allocs;
    const bool alive = ReplaySource::poll(timeout_s, out);
    if (!alive) g_count_allocs = false;  // the summary after the loop may allocate
    return alive;
  }
};

TEST(LiveEndToEnd, PerFramePathAllocatesNothingWithoutPhysics) {
#ifdef PSP_SANITIZE
  GTEST_SKIP() << "the allocation count interposes malloc, which AddressSanitizer owns: checked in "
                  "the normal build";
#endif
  io::ImuRecording rec = io::read_imu_recording(kSample);
  rec.frames.resize(300);
  pipeline::TrackerParams tp;
  tp.physics = false;  // the physics optimizer still allocates (docs/architecture.md, known gap)
  const pipeline::TrackerModel model(kModels, body::choose_body({}, io::recorded_wearer(rec)).body,
                                     tp);
  ReplayParams rp;
  rp.speed = 0;
  CountingReplay src(rec, rp);
  LiveParams p;
  p.status_period_s = 0;
  p.vmc = "127.0.0.1:9";  // discard port: sendto works without a receiver
  p.ws_port = 0;          // listening, no client
  LiveControl ctl;
  g_allocs = 0;
  const LiveSummary s = run_live(model, src, SensorMap{}, std::nullopt, p, ctl);
  g_count_allocs = false;
  EXPECT_EQ(s.frames, 300);
  EXPECT_GT(src.armed_frames, 150);
  EXPECT_EQ(g_allocs, 0) << "allocations over " << src.armed_frames << " frames";
}

TEST(LiveEndToEnd, PerFramePathWithPhysicsAllocatesNothing) {
#ifdef PSP_SANITIZE
  GTEST_SKIP() << "the allocation count interposes malloc, which AddressSanitizer owns: checked in "
                  "the normal build";
#endif
  io::ImuRecording rec = io::read_imu_recording(kSample);
  rec.frames.resize(300);
  const pipeline::TrackerModel model = demo_model(rec);  // psp, physics on the child's body
  ReplayParams rp;
  rp.speed = 0;
  CountingReplay src(rec, rp);
  LiveParams p;
  p.status_period_s = 0;
  p.vmc = "127.0.0.1:9";
  LiveControl ctl;
  g_allocs = 0;
  const LiveSummary s = run_live(model, src, SensorMap{}, std::nullopt, p, ctl);
  g_count_allocs = false;
  EXPECT_EQ(s.frames, 300);
  EXPECT_EQ(g_allocs, 0) << "allocations over " << src.armed_frames << " frames";
}

TEST(LiveEndToEnd, RawStreamIsCalibratedLiveThenTracked) {
  io::ImuRecording rec = io::read_imu_recording(kSample);
  rec.frames.resize(240);
  std::mt19937 rng(2);
  pipeline::Calibration truth;
  truth.R_mi.fill(test::random_rotation(rng));
  for (auto& R : truth.R_sb) R = test::random_rotation(rng);
  io::ImuRecording raw = rec;  // alignment, move, T-pose, then the motion, as raw sensors read it
  raw.calibrated = false;
  raw.frames.clear(), raw.gt_pose.clear(), raw.gt_trans.clear();
  for (const auto& r : raw_session(truth, rng, 0.2))
    raw.frames.push_back(ImuFrame{r.R_is, r.acc_s, r.gyro_s});
  for (const auto& f : rec.frames) {
    const auto r = pipeline::raw_from_calibrated(truth, f);
    raw.frames.push_back(ImuFrame{r.R_is, r.acc_s, r.gyro_s});
  }
  const pipeline::TrackerModel model = demo_model(rec);
  ReplayParams rp;
  rp.speed = 0;
  ReplaySource src(raw, rp);
  LiveParams p;
  p.status_period_s = 0;
  p.record_prefix = ::testing::TempDir() + "/rawlive";
  const std::string cal_out = ::testing::TempDir() + "/rawlive_cal.json";
  LiveControl ctl;
  const LiveSummary s = run_live(model, src, SensorMap{}, std::nullopt, p, ctl, cal_out);
  ASSERT_TRUE(s.calibration.has_value());
  EXPECT_GT(s.calibration_frames, 90);
  EXPECT_GT(s.frames, 240);
  for (int i = 0; i < kImus; ++i)
    EXPECT_LT(geodesic_angle(s.calibration->R_sb[size_t(i)], truth.R_sb[size_t(i)]) / kDeg, 2.0);
  const pipeline::Calibration saved = pipeline::load_calibration(cal_out);
  EXPECT_LT((saved.R_sb[3] - s.calibration->R_sb[3]).norm(), 1e-9);
  // the raw stream was recorded and re-tracks offline through the saved calibration
  io::ImuRecording again = io::read_imu_recording(p.record_prefix + "_raw.npz");
  EXPECT_FALSE(again.calibrated);
  EXPECT_EQ(long(again.frames.size()), s.frames + s.calibration_frames);
  pipeline::calibrate_recording(pipeline::load_calibration(p.record_prefix + "_calibration.json"),
                                again);
  for (int i = 0; i < kImus; ++i)  // the last frame reads the source's bone orientation
    EXPECT_LT(
        geodesic_angle(again.frames.back().R_mb[size_t(i)], rec.frames.back().R_mb[size_t(i)]) /
            kDeg,
        2.0);
}

TEST(LiveEndToEnd, EmulatedSlimeVrTrackersAreTracked) {
  io::ImuRecording rec = io::read_imu_recording(kSample);
  rec.frames.resize(300);
  rec.gt_pose.resize(300), rec.gt_trans.resize(300);
  const pipeline::TrackerModel model = demo_model(rec);
  SlimeVrSource src(0);
  SensorMap map;
  for (int i = 0; i < kImus; ++i)
    map.device[size_t(i)] = "02:50:53:50:00:0" + std::to_string(i) + "/0";
  LiveParams p;
  p.status_period_s = 0;
  p.idle_stop_s = 1.0;
  p.record_prefix = ::testing::TempDir() + "/slime";
  LiveControl ctl;
  SendParams sp;
  sp.speed = 1;
  sp.lead_in_s = 0.3;
  std::thread sender(
      [&] { send_recording(rec, "slimevr:127.0.0.1:" + std::to_string(src.port()), sp); });
  // the emulated trackers are mounted along the bones in the frame M: identity calibration
  const LiveSummary s = run_live(model, src, map, pipeline::Calibration{}, p, ctl);
  sender.join();
  EXPECT_EQ(src.device_count(), 6);
  EXPECT_GT(s.frames, 250);
  EXPECT_EQ(s.nonfinite_out, 0);
  EXPECT_EQ(s.malformed, 0);
  // arrival-time stamps, Q15 orientations and derived angular velocity: close to offline, not equal
  const pipeline::TrackResult offline =
      pipeline::track_recording(model, rec, false, pipeline::StartPose::standing);
  const Session live = read_session(p.record_prefix + ".npz");
  // arrival-time stamps: place frame k at k / 60 (no times)
  const eval::MotionDiff d = eval::diff_motions(live.motion, {}, offline.motion);
  EXPECT_LT(d.mean_deg, 5.0) << "p95 " << d.p95_deg;
}

}  // namespace
}  // namespace psp::live
