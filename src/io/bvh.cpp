#include "io/bvh.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/error.h"

namespace psp::io {

LengthUnit parse_length_unit(const std::string& s) {
  if (s == "auto") return LengthUnit::kAuto;
  if (s == "m") return LengthUnit::kMetre;
  if (s == "cm") return LengthUnit::kCentimetre;
  if (s == "mm") return LengthUnit::kMillimetre;
  if (s == "in" || s == "inch") return LengthUnit::kInch;
  throw Error("unit: expected auto, m, cm, mm or in, got '" + s + "'");
}

double metres_per_unit(LengthUnit u) {
  switch (u) {
    case LengthUnit::kMetre:
      return 1.0;
    case LengthUnit::kCentimetre:
      return 0.01;
    case LengthUnit::kMillimetre:
      return 0.001;
    case LengthUnit::kInch:
      return 0.0254;
    default:
      return 0.0;
  }
}

namespace {

enum Channel { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
  std::vector<Channel> channels;
  long line = 0;
};

Channel parse_channel(TokenStream& ts) {
  const std::string_view t = ts.next("CHANNELS");
  static const char* names[] = {"Xposition", "Yposition", "Zposition",
                                "Xrotation", "Yrotation", "Zrotation"};
  for (int c = 0; c < 6; ++c) {
    // case-insensitive: some exporters write "XPOSITION"
    if (t.size() == std::string_view(names[c]).size()) {
      bool eq = true;
      for (size_t i = 0; i < t.size() && eq; ++i)
        eq = std::tolower(static_cast<unsigned char>(t[i])) ==
             std::tolower(static_cast<unsigned char>(names[c][i]));
      if (eq) return Channel(c);
    }
  }
  ts.fail("CHANNELS", "unknown channel " + printable(t));
}

struct Hierarchy {
  SourceSkeleton skel;
  std::vector<BvhJoint> joints;
};

void expect(TokenStream& ts, std::string_view want, const char* field) {
  const std::string_view t = ts.next(field);
  if (t != want) ts.fail(field, "expected '" + std::string(want) + "', got " + printable(t));
}

Vec3 read_offset(TokenStream& ts) {
  expect(ts, "OFFSET", "OFFSET");
  Vec3 v;
  for (int k = 0; k < 3; ++k) v[k] = ts.number("OFFSET");
  return v;
}

// parses "NAME { OFFSET .. CHANNELS .. (JOINT ..|End Site ..)* }" after ROOT/JOINT
void parse_joint(TokenStream& ts, Hierarchy& h, int parent, int depth) {
  if (depth > 256) ts.fail("JOINT", "hierarchy nested deeper than 256 levels");
  const std::string name(ts.next("joint name"));
  if (name == "{") ts.fail("JOINT", "missing joint name");
  const int self = h.skel.size();
  // no body has this many joints; a 200k-joint file took 31 s (issue 16)
  if (self >= kMaxSourceJoints)
    ts.fail("JOINT", "more than " + std::to_string(kMaxSourceJoints) + " joints");
  h.skel.names.push_back(name);
  h.skel.parents.push_back(parent);
  h.skel.end_sites.push_back(Vec3::Zero());
  h.joints.push_back({});
  h.joints.back().line = ts.line();
  expect(ts, "{", name.c_str());
  h.skel.offsets.push_back(read_offset(ts));
  if (ts.peek() == "CHANNELS") {
    ts.next("CHANNELS");
    const std::string_view nt = ts.next("CHANNELS");
    long n = 0;
    if (!parse_long(nt, n) || n < 0 || n > 6)
      ts.fail("CHANNELS", "expected a channel count 0..6, got " + printable(nt));
    for (long c = 0; c < n; ++c) h.joints[size_t(self)].channels.push_back(parse_channel(ts));
  }
  for (;;) {
    const std::string_view t = ts.next(name.c_str());
    if (t == "}") return;
    if (t == "JOINT") {
      parse_joint(ts, h, self, depth + 1);
    } else if (t == "End") {
      expect(ts, "Site", "End Site");
      expect(ts, "{", "End Site");
      h.skel.end_sites[size_t(self)] = read_offset(ts);
      expect(ts, "}", "End Site");
    } else {
      ts.fail(name, "expected JOINT, End Site or '}', got " + printable(t));
    }
  }
}

// the span of the rest skeleton, used to guess the unit
double rest_span(const SourceSkeleton& s) {
  std::vector<Vec3> p;
  source_rest_fk(s, p);
  double span = 0;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t k = i + 1; k < p.size(); ++k) span = std::max(span, (p[i] - p[k]).norm());
  return span;
}

double guess_scale(const TextFile& file, const SourceSkeleton& s) {
  const double span = rest_span(s);
  if (span >= 0.3 && span < 3.0) return 1.0;         // metres
  if (span >= 25.0 && span < 300.0) return 0.01;     // centimetres (inches overlap: use --unit)
  if (span >= 300.0 && span < 3000.0) return 0.001;  // millimetres
  throw ParseError(file.name(), 0, "OFFSET",
                   fmt::format("cannot tell the length unit from a skeleton spanning {:.3g} units; "
                               "give it explicitly (m, cm, mm, in)",
                               span));
}

}  // namespace

SourceMotion read_bvh(const TextFile& file, const BvhReadParams& params) {
  TokenStream ts(file);
  if (!ts.more()) throw ParseError(file.name(), 1, "", "empty file");
  expect(ts, "HIERARCHY", "HIERARCHY");
  expect(ts, "ROOT", "ROOT");
  Hierarchy h;
  parse_joint(ts, h, -1, 0);
  if (ts.peek() == "ROOT") ts.fail("ROOT", "several ROOT joints are not supported");
  expect(ts, "MOTION", "MOTION");
  expect(ts, "Frames:", "Frames");
  const std::string_view ft = ts.next("Frames");
  long n_frames = 0;
  if (!parse_long(ft, n_frames) || n_frames < 0)
    ts.fail("Frames", "expected a frame count, got " + printable(ft));
  if (n_frames > params.max_frames)
    ts.fail("Frames",
            fmt::format("{} frames is more than the limit of {}", n_frames, params.max_frames));
  expect(ts, "Frame", "Frame Time");
  expect(ts, "Time:", "Frame Time");
  const double frame_time = ts.number("Frame Time");
  if (!(frame_time > 1e-5 && frame_time < 10))
    ts.fail("Frame Time",
            fmt::format("expected seconds per frame in (1e-5, 10), got {}", frame_time));

  SourceMotion m;
  m.file = file.name();
  m.format = "bvh";
  m.skeleton = std::move(h.skel);
  // "0.0333333" means 30 Hz: snap rates within 1e-4 of a whole number (files print few digits)
  const double rate = 1.0 / frame_time;
  const double snapped = std::abs(rate - std::round(rate)) < 1e-4 * rate ? std::round(rate) : rate;
  m.fps = params.fps_override > 0 ? params.fps_override : snapped;
  const int nj = m.skeleton.size();
  size_t n_channels = 0;
  for (const auto& j : h.joints) n_channels += j.channels.size();

  // frame lines: one frame per non-empty line
  const int remaining_lines = file.n_lines() - ts.next_line_index();
  if (n_frames > remaining_lines)
    throw ParseError(
        file.name(), file.n_lines(), "MOTION",
        fmt::format("Frames: {} declared but only {} lines follow", n_frames, remaining_lines));
  m.n_frames = int(n_frames);
  m.R_local.assign(size_t(n_frames) * nj, Mat3::Identity());
  m.t_local.resize(size_t(n_frames) * nj);
  std::vector<Vec3> pos_sum(size_t(nj), Vec3::Zero());
  std::vector<std::string_view> toks;
  int li = ts.next_line_index();
  for (long f = 0; f < n_frames; ++f) {
    do {
      if (li >= file.n_lines())
        throw ParseError(file.name(), li, "MOTION",
                         fmt::format("file ends after {} of {} frames", f, n_frames));
      split_ws(file.line(li++), toks);
    } while (toks.empty());
    if (toks.size() != n_channels)
      throw ParseError(
          file.name(), li, "frame " + std::to_string(f),
          fmt::format("{} values, expected {} (sum of CHANNELS)", toks.size(), n_channels));
    size_t k = 0;
    Mat3* R = m.R_local.data() + size_t(f) * nj;
    Vec3* t = m.t_local.data() + size_t(f) * nj;
    for (int j = 0; j < nj; ++j) {
      t[j] = m.skeleton.offsets[size_t(j)];
      Vec3 pos = Vec3::Constant(std::nan(""));
      for (Channel c : h.joints[size_t(j)].channels) {
        double v = 0;
        if (!parse_double(toks[k], v))
          throw ParseError(file.name(), li, fmt::format("frame {} value {}", f, k + 1),
                           "expected a finite number, got " + printable(toks[k]));
        ++k;
        if (c <= kZpos)
          pos[c] = v;
        else
          R[j] = R[j] * axis_rotation(c - kXrot, v * M_PI / 180.0);
      }
      for (int a = 0; a < 3; ++a)
        if (std::isfinite(pos[a])) t[j][a] = pos[a];  // raw channel value; resolved below
      if (pos.allFinite()) pos_sum[size_t(j)] += pos;
    }
  }
  // extra lines after the declared frames are ignored

  // position channels: replace the offset or add to it (see BvhReadParams)
  for (int j = 0; j < nj; ++j) {
    bool any_pos = false;
    for (Channel c : h.joints[size_t(j)].channels) any_pos |= c <= kZpos;
    if (!any_pos || n_frames == 0) continue;
    const Vec3 off = m.skeleton.offsets[size_t(j)];
    const Vec3 mean = pos_sum[size_t(j)] / double(n_frames);
    bool add = params.position_channels == BvhReadParams::PositionChannels::kAdd;
    if (params.position_channels == BvhReadParams::PositionChannels::kAuto)
      add = std::abs(mean.y() - off.y()) > std::abs(mean.y()) + 1e-9;
    if (!add) continue;
    for (long f = 0; f < n_frames; ++f) {
      Vec3& t = m.t_local[size_t(f) * nj + j];
      for (Channel c : h.joints[size_t(j)].channels)
        if (c <= kZpos) t[c] += off[c];
    }
  }

  // units
  double scale = metres_per_unit(params.unit);
  if (scale == 0) scale = guess_scale(file, m.skeleton);
  for (auto& o : m.skeleton.offsets) o *= scale;
  for (auto& e : m.skeleton.end_sites) e *= scale;
  for (auto& t : m.t_local) t *= scale;
  return m;
}

SourceMotion read_bvh(const std::string& path, const BvhReadParams& params) {
  return read_bvh(TextFile::load(path), params);
}

namespace {

// End Site offsets for the leaves, in the joint frame (rest T-pose): continue the bone
Vec3 end_site(const body::BodyShape& s, int j) {
  using namespace body;
  if (j == kHead) return Vec3(0, s.head_top, 0);
  if (j == kLFoot || j == kRFoot) return s.feet[j == kLFoot ? 0 : 1].toe_j;
  return 0.5 * s.offsets[size_t(j)];  // hands: half the wrist-hand bone again
}

void write_joint(std::string& out, const body::BodyShape& s, int j, int depth, double k,
                 const BvhWriteParams& p, const std::string& order) {
  const std::string ind(size_t(depth) * 2, ' ');
  const Vec3 o = s.offsets[size_t(j)] * k;
  out += fmt::format("{}{} {}\n{}{{\n", ind, j == 0 ? "ROOT" : "JOINT",
                     body::kJointNames[size_t(j)], ind);
  if (j == 0)
    out += fmt::format("{}  OFFSET 0 0 0\n", ind);
  else
    out += fmt::format("{}  OFFSET {:.{}g} {:.{}g} {:.{}g}\n", ind, o.x(), p.precision, o.y(),
                       p.precision, o.z(), p.precision);
  out += ind + "  CHANNELS " + (j == 0 ? "6 Xposition Yposition Zposition " : "3 ");
  for (char c : order) out += fmt::format("{}rotation ", c);
  out.back() = '\n';
  bool leaf = true;
  for (int c = 0; c < body::kNumJoints; ++c)
    if (body::kParents[size_t(c)] == j) {
      leaf = false;
      write_joint(out, s, c, depth + 1, k, p, order);
    }
  if (leaf) {
    const Vec3 e = end_site(s, j) * k;
    out += fmt::format("{}  End Site\n{}  {{\n{}    OFFSET {:.{}g} {:.{}g} {:.{}g}\n{}  }}\n", ind,
                       ind, ind, e.x(), p.precision, e.y(), p.precision, e.z(), p.precision, ind);
  }
  out += ind + "}\n";
}

}  // namespace

std::string write_bvh(const body::Motion& m, const BvhWriteParams& p) {
  const EulerOrder order = EulerOrder::parse(p.rotation_order);
  if (order.proper()) throw Error("BVH rotation order must use three different axes");
  const double k =
      1.0 / metres_per_unit(p.unit == LengthUnit::kAuto ? LengthUnit::kCentimetre : p.unit);
  const std::string ord = order.str();
  std::string out = "HIERARCHY\n";
  write_joint(out, m.shape, 0, 0, k, p, ord);
  out += fmt::format("MOTION\nFrames: {}\nFrame Time: {:.9g}\n", m.n_frames(), 1.0 / m.fps);
  const int prec = p.precision + 3;  // angles in degrees need a few more digits
  for (int f = 0; f < m.n_frames(); ++f) {
    const Vec3 r = m.root_w[size_t(f)] * k;
    out += fmt::format("{:.{}g} {:.{}g} {:.{}g}", r.x(), prec, r.y(), prec, r.z(), prec);
    const Mat3* R = m.frame(f);
    // joints in the order they appear in the hierarchy (depth first)
    std::vector<int> stack{0};
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      const Vec3 e = matrix_to_euler(R[j], order) * (180.0 / M_PI);
      out += fmt::format(" {:.{}g} {:.{}g} {:.{}g}", e[0], prec, e[1], prec, e[2], prec);
      for (int c = body::kNumJoints - 1; c > 0; --c)
        if (body::kParents[size_t(c)] == j) stack.push_back(c);
    }
    out += '\n';
  }
  return out;
}

void write_bvh_file(const std::string& path, const body::Motion& motion, const BvhWriteParams& p) {
  write_text_file(path, write_bvh(motion, p));
}

}  // namespace psp::io
