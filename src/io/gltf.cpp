#include "io/gltf.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::io {

using nlohmann::json;

SkinnedMesh skinned_mesh(const body::BodyMesh& mesh) {
  SkinnedMesh s;
  s.rest = mesh.rest;
  s.skin = mesh.skin;
  for (const auto& f : mesh.faces) {
    s.triangles.push_back({f[0], f[1], f[2]});
    if (f[3] != f[2]) s.triangles.push_back({f[0], f[2], f[3]});
  }
  return s;
}

SkinnedMesh bone_boxes(const body::BodyShape& shape) {
  SkinnedMesh s;
  std::array<Vec3, body::kNumJoints> J;  // rest joint positions
  for (int j = 0; j < body::kNumJoints; ++j)
    J[size_t(j)] =
        (j ? J[size_t(body::kParents[size_t(j)])] : Vec3::Zero()) + shape.offsets[size_t(j)];
  const double w = 0.028 * shape.height / 1.768;  // half-width: a slim limb at any size
  auto box = [&](const Vec3& a, const Vec3& b, double half, int joint) {
    Vec3 d = b - a;
    if (d.norm() < 1e-6) return;
    const Vec3 u = d.normalized();
    Vec3 p = u.cross(std::abs(u.y()) < 0.9 ? Vec3::UnitY() : Vec3::UnitX()).normalized() * half;
    Vec3 q = u.cross(p).normalized() * half;
    const int base = int(s.rest.size());
    for (int e = 0; e < 2; ++e)
      for (int k = 0; k < 4; ++k) {
        const double sp = (k == 0 || k == 3) ? -1 : 1, sq = k < 2 ? -1 : 1;
        s.rest.push_back((e ? b : a) + sp * p + sq * q);
        s.skin.joint.push_back({joint, 0, 0, 0});
        s.skin.weight.push_back({1, 0, 0, 0});
      }
    const int quads[6][4] = {{0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1},
                             {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 4, 0}};
    for (const auto& f : quads) {
      s.triangles.push_back({base + f[0], base + f[1], base + f[2]});
      s.triangles.push_back({base + f[0], base + f[2], base + f[3]});
    }
  };
  for (int j = 1; j < body::kNumJoints; ++j) {
    if (j == 22 || j == 23) continue;  // hand ends: the hand box below
    box(J[size_t(body::kParents[size_t(j)])], J[size_t(j)], j == 13 || j == 14 ? 0.6 * w : w,
        body::kParents[size_t(j)]);
  }
  for (int h : {20, 21})
    box(J[size_t(h)], J[size_t(h)] + (J[size_t(h + 2)] - J[size_t(h)]) * 2.0, 0.8 * w, h);
  const double head = shape.head_top > 0 ? shape.head_top : 0.2 * shape.height / 1.768;
  box(J[15] - Vec3(0, 0.1 * head, 0), J[15] + Vec3(0, head, 0), 0.45 * head, 15);
  for (int f : {10, 11})
    box(J[size_t(body::kParents[size_t(f)])],
        J[size_t(f)] + (J[size_t(f)] - J[size_t(body::kParents[size_t(f)])]) * 0.4, w, f);
  return s;
}

namespace {

// the binary chunk, built view by view (each 4-byte aligned)
struct Bin {
  std::vector<std::uint8_t> data;
  json views = json::array(), accessors = json::array();
  int view(const void* p, std::size_t n, int target = 0) {
    while (data.size() % 4) data.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", data.size()}, {"byteLength", n}};
    if (target) v["target"] = target;
    const auto* b = static_cast<const std::uint8_t*>(p);
    data.insert(data.end(), b, b + n);
    views.push_back(v);
    return int(views.size()) - 1;
  }
  int accessor(int view, int component, std::size_t count, const char* type,
               json extra = json::object()) {
    json a = {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}};
    a.update(extra);
    accessors.push_back(a);
    return int(accessors.size()) - 1;
  }
};
constexpr int kFloat = 5126, kUShort = 5123, kUInt = 5125, kArrayBuffer = 34962,
              kElementArray = 34963;

std::vector<float> flat(const std::vector<Vec3>& v) {
  std::vector<float> f;
  f.reserve(v.size() * 3);
  for (const Vec3& x : v) f.insert(f.end(), {float(x.x()), float(x.y()), float(x.z())});
  return f;
}

json minmax(const std::vector<Vec3>& v) {
  Vec3 lo = Vec3::Constant(1e30), hi = Vec3::Constant(-1e30);
  for (const Vec3& x : v) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  // float rounding must stay inside the bounds a validator recomputes
  return {{"min", {float(lo.x()), float(lo.y()), float(lo.z())}},
          {"max", {float(hi.x()), float(hi.y()), float(hi.z())}}};
}

}  // namespace

void write_glb(const std::string& path, const body::Motion& m, const SkinnedMesh& mesh,
               const GltfParams& p) {
  if (m.n_frames() < 1) throw Error(path + ": the motion has no frames");
  write_text_file(path, glb_bytes(m, mesh, p));
}

std::string glb_bytes(const body::Motion& m, const SkinnedMesh& mesh, const GltfParams& p) {
  const body::BodyShape& shape = m.shape;
  if (m.n_frames() < 1) throw Error("glTF: the motion has no frames");
  Bin bin;
  // mesh
  std::vector<Vec3> normals(mesh.rest.size(), Vec3::Zero());
  for (const auto& t : mesh.triangles) {
    const Vec3 n = (mesh.rest[size_t(t[1])] - mesh.rest[size_t(t[0])])
                       .cross(mesh.rest[size_t(t[2])] - mesh.rest[size_t(t[0])]);
    for (int k : t) normals[size_t(k)] += n;
  }
  for (Vec3& n : normals) n = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitY();
  const std::vector<float> pos = flat(mesh.rest), nor = flat(normals);
  std::vector<std::uint16_t> joints;
  std::vector<float> weights;
  for (size_t v = 0; v < mesh.rest.size(); ++v)
    for (int k = 0; k < 4; ++k) {  // an unused influence names joint 0 (the validator's rule)
      const float w = float(mesh.skin.weight[v][size_t(k)]);
      joints.push_back(w > 0 ? std::uint16_t(mesh.skin.joint[v][size_t(k)]) : std::uint16_t(0));
      weights.push_back(w);
    }
  std::vector<std::uint32_t> idx;
  for (const auto& t : mesh.triangles)
    for (int k : t) idx.push_back(std::uint32_t(k));
  const int a_pos = bin.accessor(bin.view(pos.data(), pos.size() * 4, kArrayBuffer), kFloat,
                                 mesh.rest.size(), "VEC3", minmax(mesh.rest));
  const int a_nor = bin.accessor(bin.view(nor.data(), nor.size() * 4, kArrayBuffer), kFloat,
                                 mesh.rest.size(), "VEC3");
  const int a_jnt = bin.accessor(bin.view(joints.data(), joints.size() * 2, kArrayBuffer), kUShort,
                                 mesh.rest.size(), "VEC4");
  const int a_wgt = bin.accessor(bin.view(weights.data(), weights.size() * 4, kArrayBuffer), kFloat,
                                 mesh.rest.size(), "VEC4");
  const int a_idx = bin.accessor(bin.view(idx.data(), idx.size() * 4, kElementArray), kUInt,
                                 idx.size(), "SCALAR");
  // skin: inverse bind matrices = translation by minus the rest joint position (frames are
  // world-aligned at rest)
  std::array<Vec3, body::kNumJoints> J;
  std::vector<float> ibm;
  for (int j = 0; j < body::kNumJoints; ++j) {
    J[size_t(j)] =
        (j ? J[size_t(body::kParents[size_t(j)])] : Vec3::Zero()) + shape.offsets[size_t(j)];
    const float c[16] = {1,
                         0,
                         0,
                         0,
                         0,
                         1,
                         0,
                         0,
                         0,
                         0,
                         1,
                         0,
                         -float(J[size_t(j)].x()),
                         -float(J[size_t(j)].y()),
                         -float(J[size_t(j)].z()),
                         1};
    ibm.insert(ibm.end(), c, c + 16);
  }
  const int a_ibm =
      bin.accessor(bin.view(ibm.data(), ibm.size() * 4), kFloat, body::kNumJoints, "MAT4");
  // animation
  const int n = m.n_frames();
  std::vector<float> times(static_cast<size_t>(n)), trans;
  for (int t = 0; t < n; ++t) times[size_t(t)] = float(t / m.fps);
  for (const Vec3& r : m.root_w)
    trans.insert(trans.end(), {float(r.x()), float(r.y()), float(r.z())});
  const int a_time = bin.accessor(bin.view(times.data(), times.size() * 4), kFloat, size_t(n),
                                  "SCALAR", {{"min", {times.front()}}, {"max", {times.back()}}});
  const int a_trans =
      bin.accessor(bin.view(trans.data(), trans.size() * 4), kFloat, size_t(n), "VEC3");
  json samplers = json::array(), channels = json::array();
  samplers.push_back({{"input", a_time}, {"output", a_trans}, {"interpolation", "LINEAR"}});
  channels.push_back({{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}});
  for (int j = 0; j < body::kNumJoints; ++j) {
    std::vector<float> q;
    Quat prev = Quat::Identity();
    for (int t = 0; t < n; ++t) {
      Quat r(m.frame(t)[j]);
      if (r.dot(prev) < 0)
        r.coeffs() = -r.coeffs();  // continuous signs: linear interpolation takes the short way
      prev = r;
      q.insert(q.end(),
               {float(r.x()), float(r.y()), float(r.z()), float(r.w())});  // glTF order x, y, z, w
    }
    const int a = bin.accessor(bin.view(q.data(), q.size() * 4), kFloat, size_t(n), "VEC4");
    samplers.push_back({{"input", a_time}, {"output", a}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", j + 1}, {"target", {{"node", j}, {"path", "rotation"}}}});
  }
  // nodes: joints 0-23, the mesh 24
  json nodes = json::array();
  for (int j = 0; j < body::kNumJoints; ++j) {
    json node = {{"name", body::kJointNames[size_t(j)]}};
    const Vec3 t = j ? shape.offsets[size_t(j)] : m.root_w[0];
    node["translation"] = {t.x(), t.y(), t.z()};
    json children = json::array();
    for (int c = 1; c < body::kNumJoints; ++c)
      if (body::kParents[size_t(c)] == j) children.push_back(c);
    if (!children.empty()) node["children"] = children;
    nodes.push_back(node);
  }
  nodes.push_back({{"name", p.name + "_body"}, {"mesh", 0}, {"skin", 0}});
  json joints_list = json::array();
  for (int j = 0; j < body::kNumJoints; ++j) joints_list.push_back(j);
  json doc = {
      {"asset",
       {{"version", "2.0"},
        {"generator", "psp export (github.com/psp: sparse-IMU motion capture)"}}},
      {"scene", 0},
      {"scenes", {{{"name", p.name}, {"nodes", {0, body::kNumJoints}}}}},
      {"nodes", nodes},
      {"meshes",
       {{{"name", p.name + "_mesh"},
         {"primitives",
          {{{"attributes",
             {{"POSITION", a_pos}, {"NORMAL", a_nor}, {"JOINTS_0", a_jnt}, {"WEIGHTS_0", a_wgt}}},
            {"indices", a_idx},
            {"material", 0}}}}}}},
      {"materials",
       {{{"name", "skin"},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", p.color}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.8}}}}}},
      {"skins", {{{"joints", joints_list}, {"skeleton", 0}, {"inverseBindMatrices", a_ibm}}}},
      {"animations",
       {{{"name", p.name + "_motion"}, {"samplers", samplers}, {"channels", channels}}}},
      {"accessors", bin.accessors},
      {"bufferViews", bin.views},
  };
  while (bin.data.size() % 4) bin.data.push_back(0);
  doc["buffers"] = {{{"byteLength", bin.data.size()}}};
  std::string js = doc.dump();
  while (js.size() % 4) js.push_back(' ');
  const std::uint32_t total =
      12 + 8 + std::uint32_t(js.size()) + 8 + std::uint32_t(bin.data.size());
  std::string out;
  auto u32 = [&](std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out.append("glTF");
  u32(2), u32(total);
  u32(std::uint32_t(js.size())), u32(0x4E4F534A), out += js;  // "JSON"
  u32(std::uint32_t(bin.data.size())), u32(0x004E4942);       // "BIN\0"
  out.append(reinterpret_cast<const char*>(bin.data.data()), bin.data.size());
  return out;
}

namespace {
std::uint32_t rd32(const std::string& s, size_t at) {
  std::uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}
int components(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT4") return 16;
  return type == "VEC2" ? 2 : 0;
}
}  // namespace

GlbContents read_glb(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open");
  const std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& what) { return Error(path + ": " + what); };
  if (s.size() < 28 || s.compare(0, 4, "glTF") != 0) throw bad("header: not a glb (magic)");
  if (rd32(s, 4) != 2) throw bad("header: version " + std::to_string(rd32(s, 4)) + ", expected 2");
  if (rd32(s, 8) != s.size())
    throw bad("header: length " + std::to_string(rd32(s, 8)) + " but the file has " +
              std::to_string(s.size()));
  const std::uint32_t jlen = rd32(s, 12);
  if (rd32(s, 16) != 0x4E4F534A || 20 + size_t(jlen) + 8 > s.size() || jlen % 4)
    throw bad("chunk 0: not a JSON chunk");
  const json doc = json::parse(s.substr(20, jlen));
  const size_t bin_at = 20 + jlen;
  const std::uint32_t blen = rd32(s, bin_at);
  if (rd32(s, bin_at + 4) != 0x004E4942 || bin_at + 8 + blen != s.size())
    throw bad("chunk 1: not a BIN chunk filling the file");
  const char* bin = s.data() + bin_at + 8;
  if (doc.at("asset").at("version") != "2.0") throw bad("asset.version: expected 2.0");
  if (doc.at("buffers").at(0).at("byteLength").get<size_t>() > blen)
    throw bad("buffers[0].byteLength exceeds the BIN chunk");
  // every accessor inside its view, every view inside the buffer
  const json& views = doc.at("bufferViews");
  for (size_t i = 0; i < views.size(); ++i)
    if (views[i].at("byteOffset").get<size_t>() + views[i].at("byteLength").get<size_t>() > blen)
      throw bad("bufferViews[" + std::to_string(i) + "]: outside the buffer");
  const json& acc = doc.at("accessors");
  auto floats = [&](int a) {
    const json& x = acc.at(size_t(a));
    const json& v = views.at(x.at("bufferView").get<size_t>());
    const size_t n = x.at("count").get<size_t>() * size_t(components(x.at("type")));
    const size_t off = v.at("byteOffset").get<size_t>() + x.value("byteOffset", size_t(0));
    if (x.at("componentType") != kFloat)
      throw bad("accessors[" + std::to_string(a) + "]: expected float");
    if (off + n * 4 > v.at("byteOffset").get<size_t>() + v.at("byteLength").get<size_t>())
      throw bad("accessors[" + std::to_string(a) + "]: runs past its buffer view");
    std::vector<float> out(n);
    std::memcpy(out.data(), bin + off, n * 4);
    return out;
  };
  GlbContents g;
  const json& nodes = doc.at("nodes");
  g.nodes = int(nodes.size());
  const json& skin = doc.at("skins").at(0);
  g.joints = int(skin.at("joints").size());
  if (g.joints != body::kNumJoints) throw bad("skins[0].joints: expected 24 joints");
  g.parent.assign(size_t(g.joints), -1);
  for (int j = 0; j < g.joints; ++j) {
    const json& nd = nodes.at(size_t(j));
    for (const auto& c : nd.value("children", json::array())) g.parent.at(c.get<size_t>()) = j;
    const auto t = nd.value("translation", std::vector<double>{0, 0, 0});
    g.rest_translation.emplace_back(t[0], t[1], t[2]);
  }
  const json& prim = doc.at("meshes").at(0).at("primitives").at(0);
  const int a_pos = prim.at("attributes").at("POSITION");
  const std::vector<float> pos = floats(a_pos);
  g.vertices = int(pos.size() / 3);
  for (int v = 0; v < g.vertices; ++v)
    g.positions.emplace_back(pos[size_t(v) * 3], pos[size_t(v) * 3 + 1], pos[size_t(v) * 3 + 2]);
  const auto lo = acc.at(size_t(a_pos)).at("min"), hi = acc.at(size_t(a_pos)).at("max");
  for (const Vec3& p : g.positions)
    for (int k = 0; k < 3; ++k)
      if (float(p[k]) < lo[size_t(k)].get<float>() || float(p[k]) > hi[size_t(k)].get<float>())
        throw bad("POSITION: outside its min / max");
  g.triangles = int(acc.at(prim.at("indices").get<size_t>()).at("count").get<size_t>() / 3);
  for (const char* attr : {"NORMAL", "JOINTS_0", "WEIGHTS_0"})
    if (acc.at(prim.at("attributes").at(attr).get<size_t>()).at("count").get<int>() != g.vertices)
      throw bad(std::string(attr) + ": count differs from POSITION");
  {  // skin data
    const json& ja = acc.at(prim.at("attributes").at("JOINTS_0").get<size_t>());
    const json& jv = views.at(ja.at("bufferView").get<size_t>());
    if (ja.at("componentType") != kUShort || ja.at("type") != "VEC4")
      throw bad("JOINTS_0: expected unsigned short VEC4");
    const size_t off = jv.at("byteOffset").get<size_t>() + ja.value("byteOffset", size_t(0));
    if (off + size_t(g.vertices) * 8 >
        jv.at("byteOffset").get<size_t>() + jv.at("byteLength").get<size_t>())
      throw bad("JOINTS_0: runs past its view");
    for (int v = 0; v < g.vertices; ++v) {
      std::uint16_t q[4];
      std::memcpy(q, bin + off + size_t(v) * 8, 8);
      for (int k = 0; k < 4; ++k)
        if (q[k] >= g.joints)
          throw bad("JOINTS_0: joint index " + std::to_string(q[k]) + " out of range");
      g.skin_joints.push_back({q[0], q[1], q[2], q[3]});
    }
    const std::vector<float> w = floats(prim.at("attributes").at("WEIGHTS_0"));
    for (int v = 0; v < g.vertices; ++v) {
      const float* x = &w[size_t(v) * 4];
      if (std::abs(x[0] + x[1] + x[2] + x[3] - 1) > 1e-3)
        throw bad("WEIGHTS_0: vertex " + std::to_string(v) + " weights do not sum to 1");
      g.skin_weights.push_back({x[0], x[1], x[2], x[3]});
    }
    const std::vector<float> ibm = floats(skin.at("inverseBindMatrices"));
    if (ibm.size() != size_t(g.joints) * 16)
      throw bad("inverseBindMatrices: expected one per joint");
    for (int j = 0; j < g.joints; ++j) {
      Eigen::Matrix4d M;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
          M(r, c) = ibm[size_t(j) * 16 + size_t(c) * 4 + size_t(r)];  // column-major
      g.inverse_bind.push_back(M);
    }
  }
  const json& anim = doc.at("animations").at(0);
  g.rotation.clear();
  for (const auto& ch : anim.at("channels")) {
    const json& smp = anim.at("samplers").at(ch.at("sampler").get<size_t>());
    const std::vector<float> in = floats(smp.at("input")), out = floats(smp.at("output"));
    if (g.times.empty()) g.times = in;
    const int node = ch.at("target").at("node"), frames = int(in.size());
    g.frames = frames;
    const std::string path_ = ch.at("target").at("path");
    if (path_ == "translation") {
      if (out.size() != size_t(frames) * 3)
        throw bad("animation translation: output count differs from input");
      for (int t = 0; t < frames; ++t)
        g.root_translation.emplace_back(out[size_t(t) * 3], out[size_t(t) * 3 + 1],
                                        out[size_t(t) * 3 + 2]);
    } else if (path_ == "rotation") {
      if (out.size() != size_t(frames) * 4)
        throw bad("animation rotation: output count differs from input");
      g.rotation.resize(size_t(frames));
      for (int t = 0; t < frames; ++t) {
        const float* q = &out[size_t(t) * 4];
        g.rotation[size_t(t)][size_t(node)] = Quat(q[3], q[0], q[1], q[2]);
      }
    }
  }
  return g;
}

}  // namespace psp::io
