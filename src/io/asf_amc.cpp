#include "io/asf_amc.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>

#include "core/error.h"

namespace psp::io {

namespace {

std::string lower(std::string_view s) { return to_lower(s); }

struct BoneData {
  std::string name;
  Vec3 direction = Vec3::Zero();
  double length = 0;
  Vec3 axis = Vec3::Zero();
  std::string axis_order = "XYZ";
  std::vector<std::string> dofs;
  long line = 0;
};

// the three numbers and order of an `axis` line: "axis 0 0 20 XYZ"
void parse_axis(const std::vector<std::string_view>& t, const TextFile& f, long line, BoneData& b) {
  if (t.size() != 5) throw ParseError(f.name(), line, "axis", "expected 'axis ax ay az ORDER'");
  for (int k = 0; k < 3; ++k)
    if (!parse_double(t[size_t(k) + 1], b.axis[k]))
      throw ParseError(f.name(), line, "axis",
                       "expected a number, got " + printable(t[size_t(k) + 1]));
  b.axis_order = std::string(t[4]);
  try {
    EulerOrder::parse(b.axis_order);
  } catch (const Error& e) {
    throw ParseError(f.name(), line, "axis", e.what());
  }
}

Vec3 parse_vec3(const std::vector<std::string_view>& t, const TextFile& f, long line,
                const char* field) {
  if (t.size() < 4) throw ParseError(f.name(), line, field, "expected three numbers");
  Vec3 v;
  for (int k = 0; k < 3; ++k)
    if (!parse_double(t[size_t(k) + 1], v[k]))
      throw ParseError(f.name(), line, field,
                       "expected a number, got " + printable(t[size_t(k) + 1]));
  return v;
}

bool valid_dof(const std::string& d) {
  return d == "rx" || d == "ry" || d == "rz" || d == "tx" || d == "ty" || d == "tz" || d == "l";
}

}  // namespace

// One pass over the file's sections (:units, :root, :bonedata, :hierarchy) in the order the format
// gives them; 148 lines because each section's keywords update the same skeleton under
// construction and the same line position for error messages (issue 17: kept whole on purpose).
AsfSkeleton read_asf(const TextFile& f) {
  AsfSkeleton asf;
  asf.file = f.name();
  std::vector<BoneData> bones;
  std::vector<std::pair<std::string, std::vector<std::string>>> hierarchy;
  std::vector<long> hierarchy_lines;
  double length_unit = 1.0;
  bool degrees = true;
  std::string section;
  std::vector<std::string_view> t;
  BoneData* cur = nullptr;
  bool in_limits = false;
  for (int i = 0; i < f.n_lines(); ++i) {
    const long line = i + 1;
    split_ws(f.line(i), t);
    if (t.empty() || t[0][0] == '#') continue;
    if (t[0][0] == ':') {
      section = lower(t[0]);
      cur = nullptr;
      continue;  // :version, :name, :documentation ... carry nothing we need
    }
    const std::string key = lower(t[0]);
    if (section == ":units") {
      if (t.size() < 2) throw ParseError(f.name(), line, key, "missing value");
      if (key == "length" && (!parse_double(t[1], length_unit) || length_unit <= 0))
        throw ParseError(f.name(), line, "length",
                         "expected a positive number, got " + printable(t[1]));
      if (key == "angle") degrees = lower(t[1]) != "rad";
    } else if (section == ":root") {
      if (key == "order") {
        for (size_t k = 1; k < t.size(); ++k) {
          const std::string o = lower(t[k]);
          if (!valid_dof(o) || o == "l")
            throw ParseError(f.name(), line, "order", "unknown channel " + printable(t[k]));
          asf.root_order.push_back(o);
        }
      } else if (key == "axis" && t.size() >= 2) {
        asf.root_axis = std::string(t[1]);
        try {
          EulerOrder::parse(asf.root_axis);
        } catch (const Error& e) {
          throw ParseError(f.name(), line, "axis", e.what());
        }
      } else if (key == "position") {
        asf.root_position = parse_vec3(t, f, line, "position");
      }
    } else if (section == ":bonedata") {
      if (key == "begin") {
        // no body has this many bones; a 20k-bone file took 30 s (issue 16)
        if (bones.size() >= kMaxSourceJoints)
          throw ParseError(f.name(), line, "bonedata",
                           "more than " + std::to_string(kMaxSourceJoints) + " bones");
        bones.emplace_back();
        cur = &bones.back();
        cur->line = line;
        in_limits = false;
      } else if (!cur) {
        throw ParseError(f.name(), line, key, "outside a begin/end block");
      } else if (key == "end") {
        if (cur->name.empty()) throw ParseError(f.name(), line, "bone", "bone without a name");
        cur = nullptr;
      } else if (key == "name" && t.size() >= 2) {
        cur->name = std::string(t[1]);
      } else if (key == "direction") {
        cur->direction = parse_vec3(t, f, line, "direction");
      } else if (key == "length") {
        if (t.size() < 2 || !parse_double(t[1], cur->length) || cur->length < 0)
          throw ParseError(f.name(), line, "length", "expected a length >= 0");
      } else if (key == "axis") {
        parse_axis(t, f, line, *cur);
      } else if (key == "dof") {
        for (size_t k = 1; k < t.size(); ++k) {
          const std::string d = lower(t[k]);
          if (!valid_dof(d))
            throw ParseError(f.name(), line, "dof", "unknown dof " + printable(t[k]));
          cur->dofs.push_back(d);
        }
        in_limits = false;
      } else if (key == "limits" || (in_limits && t[0][0] == '(')) {
        in_limits = true;  // joint limits are not used
      }
    } else if (section == ":hierarchy") {
      if (key == "begin" || key == "end") continue;
      std::vector<std::string> kids;
      for (size_t k = 1; k < t.size(); ++k) kids.emplace_back(t[k]);
      hierarchy.emplace_back(std::string(t[0]), kids);
      hierarchy_lines.push_back(line);
    }
  }
  if (bones.empty()) throw ParseError(f.name(), 0, ":bonedata", "no bones found");
  if (hierarchy.empty()) throw ParseError(f.name(), 0, ":hierarchy", "no hierarchy found");
  asf.metres_per_unit = 0.0254 / length_unit;
  asf.radians_per_angle_unit = degrees ? M_PI / 180.0 : 1.0;

  // joints in hierarchy order (parents first), root first
  std::map<std::string, int> bone_index;
  for (size_t b = 0; b < bones.size(); ++b) {
    if (bone_index.count(bones[b].name))
      throw ParseError(f.name(), bones[b].line, "name", "duplicate bone " + bones[b].name);
    bone_index[bones[b].name] = int(b);
  }
  SourceSkeleton& s = asf.skeleton;
  std::map<std::string, int> joint_of;
  auto add_joint = [&](const std::string& name, int parent, const Vec3& offset, const Mat3& C,
                       std::vector<std::string> dofs) {
    joint_of[name] = s.size();
    s.names.push_back(name);
    s.parents.push_back(parent);
    s.offsets.push_back(offset);
    s.end_sites.push_back(Vec3::Zero());
    asf.C.push_back(C);
    asf.dofs.push_back(std::move(dofs));
  };
  add_joint("root", -1, asf.root_position * asf.metres_per_unit, Mat3::Identity(), {});
  const double rad = asf.radians_per_angle_unit;
  // repeat passes so that hierarchy lines may come in any order
  std::vector<bool> done(hierarchy.size(), false);
  for (size_t pass = 0, progress = 1; progress; ++pass) {
    progress = 0;
    for (size_t h = 0; h < hierarchy.size(); ++h) {
      if (done[h] || !joint_of.count(hierarchy[h].first)) continue;
      done[h] = true;
      progress = 1;
      const int parent = joint_of[hierarchy[h].first];
      const std::string& pname = hierarchy[h].first;
      Vec3 parent_end = Vec3::Zero();  // the parent bone's vector: the child's offset
      if (pname != "root") {
        const BoneData& pb = bones[size_t(bone_index[pname])];
        parent_end = pb.direction.normalized() * pb.length * asf.metres_per_unit;
      }
      for (const std::string& kid : hierarchy[h].second) {
        if (!bone_index.count(kid))
          throw ParseError(f.name(), hierarchy_lines[h], ":hierarchy", "unknown bone " + kid);
        if (joint_of.count(kid))
          throw ParseError(f.name(), hierarchy_lines[h], ":hierarchy",
                           "bone " + kid + " has two parents");
        const BoneData& b = bones[size_t(bone_index[kid])];
        if (b.direction.norm() < 1e-12 && b.length > 0)
          throw ParseError(f.name(), b.line, "direction", "zero direction for bone " + kid);
        const Mat3 C = euler_extrinsic_to_matrix(b.axis * rad, EulerOrder::parse(b.axis_order));
        add_joint(kid, parent, parent_end, C, b.dofs);
      }
    }
  }
  // leaves: the end of the bone is an End Site
  for (int j = 1; j < s.size(); ++j) {
    bool leaf = std::find(s.parents.begin(), s.parents.end(), j) == s.parents.end();
    if (!leaf) continue;
    const BoneData& b = bones[size_t(bone_index[s.names[size_t(j)]])];
    s.end_sites[size_t(j)] = b.direction.normalized() * b.length * asf.metres_per_unit;
  }
  return asf;
}

AsfSkeleton read_asf(const std::string& path) { return read_asf(TextFile::load(path)); }

namespace {

// extrinsic composition of the listed rotation dofs: the first listed is applied first
Mat3 dof_rotation(const std::vector<std::string>& dofs, const double* v, double rad) {
  Mat3 M = Mat3::Identity();
  for (size_t k = 0; k < dofs.size(); ++k) {
    const std::string& d = dofs[k];
    if (d[0] == 'r') M = axis_rotation(d[1] - 'x', v[k] * rad) * M;
  }
  return M;
}

}  // namespace

SourceMotion read_amc(const TextFile& f, const AsfSkeleton& asf, const AmcReadParams& params) {
  const SourceSkeleton& s = asf.skeleton;
  const int nj = s.size();
  SourceMotion m;
  m.file = f.name();
  m.format = "asf/amc";
  m.skeleton = s;
  m.fps = params.fps;
  std::map<std::string, int> index;
  for (int j = 0; j < nj; ++j) index[s.names[size_t(j)]] = j;

  double rad = asf.radians_per_angle_unit;
  std::vector<std::string_view> t;
  std::vector<double> vals;
  std::vector<bool> seen(static_cast<size_t>(nj), false);
  int i = 0;
  // header: comments and :KEYWORDS
  for (; i < f.n_lines(); ++i) {
    split_ws(f.line(i), t);
    if (t.empty() || t[0][0] == '#') continue;
    if (t[0][0] == ':') {
      if (lower(t[0]) == ":radians") rad = 1.0;
      if (lower(t[0]) == ":degrees") rad = M_PI / 180.0;
      continue;
    }
    break;
  }
  const EulerOrder root_axis = EulerOrder::parse(asf.root_axis);
  for (; i < f.n_lines();) {
    split_ws(f.line(i), t);
    if (t.empty()) {
      ++i;
      continue;
    }
    long frame_no = 0;
    if (t.size() != 1 || !parse_long(t[0], frame_no))
      throw ParseError(f.name(), i + 1, "frame", "expected a frame number, got " + printable(t[0]));
    if (m.n_frames >= params.max_frames)
      throw ParseError(f.name(), i + 1, "frame",
                       fmt::format("more than {} frames", params.max_frames));
    ++i;
    const size_t base = size_t(m.n_frames) * nj;
    m.R_local.resize(base + nj, Mat3::Identity());
    m.t_local.resize(base + nj);
    for (int j = 0; j < nj; ++j) m.t_local[base + j] = s.offsets[size_t(j)];
    std::fill(seen.begin(), seen.end(), false);
    for (; i < f.n_lines(); ++i) {
      split_ws(f.line(i), t);
      if (t.empty()) continue;
      long dummy;
      if (t.size() == 1 && parse_long(t[0], dummy)) break;  // next frame
      const std::string name(t[0]);
      auto it = index.find(name);
      if (it == index.end())
        throw ParseError(f.name(), i + 1, name, "bone not in the skeleton " + asf.file);
      const int j = it->second;
      if (seen[size_t(j)]) throw ParseError(f.name(), i + 1, name, "bone given twice in one frame");
      seen[size_t(j)] = true;
      const size_t want = j == 0 ? asf.root_order.size() : asf.dofs[size_t(j)].size();
      if (t.size() - 1 != want)
        throw ParseError(f.name(), i + 1, name,
                         fmt::format("{} values, expected {}", t.size() - 1, want));
      vals.resize(want);
      for (size_t k = 0; k < want; ++k)
        if (!parse_double(t[k + 1], vals[k]))
          throw ParseError(f.name(), i + 1, fmt::format("{} value {}", name, k + 1),
                           "expected a finite number, got " + printable(t[k + 1]));
      if (j == 0) {
        Vec3 pos = Vec3::Zero(), ang = Vec3::Zero();
        for (size_t k = 0; k < want; ++k) {
          const std::string& o = asf.root_order[k];
          if (o.size() == 2 && o[0] == 't') pos[o[1] - 'x'] = vals[k];
          if (o.size() == 2 && o[0] == 'r') ang[o[1] - 'x'] = vals[k];
        }
        m.t_local[base] = asf.root_position * asf.metres_per_unit + pos * asf.metres_per_unit;
        // angles in the root axis order, applied first to last (extrinsic)
        const Vec3 ordered(ang[root_axis.axis[0]], ang[root_axis.axis[1]], ang[root_axis.axis[2]]);
        m.R_local[base] = euler_extrinsic_to_matrix(ordered * rad, root_axis);
      } else {
        const Mat3& C = asf.C[size_t(j)];
        m.R_local[base + j] =
            C * dof_rotation(asf.dofs[size_t(j)], vals.data(), rad) * C.transpose();
      }
    }
    ++m.n_frames;
  }
  if (m.n_frames == 0) throw ParseError(f.name(), f.n_lines(), "frame", "no frames");
  return m;
}

SourceMotion read_amc(const std::string& path, const AsfSkeleton& asf,
                      const AmcReadParams& params) {
  return read_amc(TextFile::load(path), asf, params);
}

std::string find_asf_for(const std::string& amc_path) {
  namespace fs = std::filesystem;
  const fs::path p(amc_path);
  const std::string stem = p.stem().string();
  std::string best;
  size_t best_len = 0;
  for (const fs::path& dir :
       {p.parent_path(), p.parent_path().parent_path() / "asf", p.parent_path() / "asf"}) {
    std::error_code ec;
    if (!fs::is_directory(dir.empty() ? "." : dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir.empty() ? "." : dir, ec)) {
      if (lower(e.path().extension().string()) != ".asf") continue;
      const std::string s = e.path().stem().string();
      if (stem.compare(0, s.size(), s) == 0 && s.size() > best_len) {
        best = e.path().string();
        best_len = s.size();
      }
    }
  }
  return best;
}

}  // namespace psp::io
