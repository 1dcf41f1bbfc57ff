#include "body/mpfb2.h"

#include <fmt/format.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::body {

namespace fs = std::filesystem;

namespace {

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open (is the MPFB2 data folder complete?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": invalid JSON: " + e.what());
  }
}

std::string read_gzip(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) throw Error(path + ": cannot open");
  std::string out;
  char buf[1 << 16];
  int n;
  while ((n = gzread(f, buf, sizeof buf)) > 0) out.append(buf, size_t(n));
  const bool bad = n < 0;
  gzclose(f);
  if (bad) throw Error(path + ": gzip read error");
  return out;
}

void load_obj(const std::string& path, Mpfb2Assets& a) {
  const TextFile file = TextFile::load(path);
  std::vector<std::string_view> t;
  std::string group;
  for (int i = 0; i < file.n_lines(); ++i) {
    split_ws(file.line(i), t);
    if (t.empty()) continue;
    if (t[0] == "v") {
      Vec3 v;
      for (int k = 0; k < 3; ++k)
        if (t.size() < 4 || !parse_double(t[size_t(k) + 1], v[k]))
          throw ParseError(path, i + 1, "v", "expected three numbers");
      a.base_dm.push_back(v);
    } else if (t[0] == "g") {
      group = t.size() > 1 ? std::string(t[1]) : "";
    } else if (t[0] == "f" && group == "body") {
      if (t.size() < 4 || t.size() > 5)
        throw ParseError(path, i + 1, "f", "expected a triangle or a quad");
      std::array<int, 4> q{};
      for (size_t k = 1; k < t.size(); ++k) {
        long idx = 0;
        const std::string_view s = t[k].substr(0, t[k].find('/'));
        if (!parse_long(s, idx) || idx < 1) throw ParseError(path, i + 1, "f", "bad vertex index");
        q[k - 1] = int(idx - 1);
      }
      if (t.size() == 4) q[3] = q[2];
      a.body_faces.push_back(q);
    }
  }
  for (const auto& f : a.body_faces)
    for (int v : f)
      if (v >= int(a.base_dm.size())) throw Error(path + ": face index beyond the vertices");
}

BonePlacement placement(const nlohmann::json& j, const Mpfb2Assets& a, const std::string& where) {
  BonePlacement p;
  const std::string s = j.at("strategy").get<std::string>();
  if (s == "CUBE") {
    p.kind = BonePlacement::kCube;
    const std::string cube = j.at("cube_name").get<std::string>();
    auto it = a.groups.find(cube);
    if (it == a.groups.end()) throw Error(where + ": unknown vertex group " + cube);
    p.vertices = it->second;
  } else if (s == "VERTEX") {
    p.kind = BonePlacement::kVertex;
    p.vertices = {j.at("vertex_index").get<int>()};
  } else if (s == "MEAN") {
    p.kind = BonePlacement::kMean;
    p.vertices = j.at("vertex_indices").get<std::vector<int>>();
  } else {
    throw Error(where + ": unknown strategy " + s);
  }
  for (int v : p.vertices)
    if (v < 0 || v >= int(a.base_dm.size())) throw Error(where + ": vertex index out of range");
  return p;
}

}  // namespace

std::shared_ptr<const Mpfb2Assets> Mpfb2Assets::load(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error("MPFB2 data folder not found: " + dir);
  auto a = std::make_shared<Mpfb2Assets>();
  a->dir = dir;
  load_obj(dir + "/3dobjs/base.obj", *a);
  // vertex groups: {"name": [[first, last], ...]} with inclusive ranges
  const std::string groups_path = dir + "/mesh_metadata/basemesh_vertex_groups.json";
  const nlohmann::json groups_json = read_json(groups_path);  // keep alive: items() refers to it
  for (const auto& [name, ranges] : groups_json.items()) {
    std::vector<int>& g = a->groups[name];
    for (const auto& r : ranges) {
      const int lo = r.at(0).get<int>(), hi = r.at(1).get<int>();
      if (lo < 0 || hi < lo || hi >= int(a->base_dm.size()))
        throw Error(groups_path + ": bad range in " + name);
      for (int v = lo; v <= hi; ++v) g.push_back(v);
    }
  }
  const std::string rig_path = dir + "/rigs/standard/rig.game_engine.json";
  const nlohmann::json rig_json = read_json(rig_path);
  try {
    for (const auto& [name, b] : rig_json.items()) {
      RigBone bone;
      bone.name = name;
      bone.parent = b.value("parent", "");
      bone.head = placement(b.at("head"), *a, rig_path + ": " + name + ".head");
      bone.tail = placement(b.at("tail"), *a, rig_path + ": " + name + ".tail");
      a->bones.push_back(bone);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(rig_path + ": " + e.what());
  }
  const std::string w_path = dir + "/rigs/standard/weights.game_engine.json";
  const nlohmann::json weights_json = read_json(w_path);
  try {
    for (const auto& [name, list] : weights_json.at("weights").items()) {
      auto& w = a->weights[name];
      for (const auto& e : list) {
        const int v = e.at(0).get<int>();
        if (v < 0 || v >= int(a->base_dm.size()))
          throw Error(w_path + ": vertex index out of range in " + name);
        w.emplace_back(v, e.at(1).get<double>());
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(w_path + ": " + e.what());
  }
  return a;
}

const Target& Mpfb2Assets::target(const std::string& rel) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = cache_.find(rel);
  if (it != cache_.end()) return *it->second;
  const std::string path = dir + "/targets/macrodetails/" + rel;
  auto t = std::make_unique<Target>();
  if (fs::exists(path)) {
    const TextFile f = TextFile::from_string(path, read_gzip(path));
    std::vector<std::string_view> tok;
    for (int i = 0; i < f.n_lines(); ++i) {
      split_ws(f.line(i), tok);
      if (tok.empty() || tok[0][0] == '#') continue;
      long idx = 0;
      Vec3 d;
      bool ok =
          tok.size() == 4 && parse_long(tok[0], idx) && idx >= 0 && idx < long(base_dm.size());
      for (int k = 0; ok && k < 3; ++k) ok = parse_double(tok[size_t(k) + 1], d[k]);
      if (!ok) throw ParseError(path, i + 1, "target", "expected 'index dx dy dz'");
      t->index.push_back(int(idx));
      t->delta_dm.push_back(d);
    }
  }
  // a missing file is an empty target: MakeHuman has no baby proportion targets, and the
  // average-average universal targets are empty by design (data README)
  return *(cache_[rel] = std::move(t));
}

double age_slider_from_years(double years) {
  return years < 25 ? (years - 1) / 48.0 : 0.5 + (years - 25) / 130.0;
}

double years_from_age_slider(double a) { return a < 0.5 ? 1 + 48 * a : 25 + 130 * (a - 0.5); }

namespace {

struct Factor {
  std::vector<std::pair<std::string, double>> parts;  // (name, weight), zero weights dropped
};

Factor gender_factor(double g) { return {{{"female", 1 - g}, {"male", g}}}; }

// data README: MakeHuman's age blending
Factor age_factor(double a) {
  Factor f;
  if (a < 0.5) {
    const double baby = std::max(0.0, 1 - 5.333 * a);
    const double young = std::max(0.0, 3.2 * (a - 0.1875));
    const double child = std::max(0.0, std::min(1.0, 5.333 * a) - young);
    f.parts = {{"baby", baby}, {"child", child}, {"young", young}};
  } else {
    const double old = 2 * a - 1;
    f.parts = {{"young", 1 - old}, {"old", old}};
  }
  return f;
}

// min / average / max around 0.5 (muscle, weight)
Factor three_level(double v, const char* lo, const char* mid, const char* hi) {
  if (v < 0.5) return {{{lo, 1 - v / 0.5}, {mid, v / 0.5}}};
  return {{{mid, 1 - (v - 0.5) / 0.5}, {hi, (v - 0.5) / 0.5}}};
}

// a one-sided pair: below 0.5 the low target, above it the high one (height, proportions)
Factor two_sided(double v, const char* lo, const char* hi) {
  if (v < 0.5) return {{{lo, 1 - v / 0.5}}};
  return {{{hi, (v - 0.5) / 0.5}}};
}

// all products of factors: "a-b-c" names with product weights
std::vector<std::pair<std::string, double>> combine(const std::vector<Factor>& fs) {
  std::vector<std::pair<std::string, double>> out = {{"", 1.0}};
  for (const Factor& f : fs) {
    std::vector<std::pair<std::string, double>> next;
    for (const auto& [name, w] : out)
      for (const auto& [part, pw] : f.parts)
        if (w * pw > 1e-9) next.emplace_back(name.empty() ? part : name + "-" + part, w * pw);
    out = next;
  }
  return out;
}

}  // namespace

std::vector<std::pair<std::string, double>> macro_targets(const MacroSliders& s) {
  std::vector<std::pair<std::string, double>> out;
  const Factor gender = gender_factor(s.gender), age = age_factor(s.age);
  const Factor muscle = three_level(s.muscle, "minmuscle", "averagemuscle", "maxmuscle");
  const Factor weight = three_level(s.weight, "minweight", "averageweight", "maxweight");
  // the age and sex shape lives in the race targets (data README)
  const Factor race{{{"african", s.race[0]}, {"asian", s.race[1]}, {"caucasian", s.race[2]}}};
  for (const auto& [n, w] : combine({race, gender, age})) out.emplace_back(n + ".target.gz", w);
  for (const auto& [n, w] : combine({gender, age, muscle, weight}))
    out.emplace_back("universal-" + n + ".target.gz", w);
  for (const auto& [n, w] :
       combine({gender, age, muscle, weight, two_sided(s.height, "minheight", "maxheight")}))
    out.emplace_back("height/" + n + ".target.gz", w);
  for (const auto& [n, w] :
       combine({gender, age, muscle, weight,
                two_sided(s.proportions, "uncommonproportions", "idealproportions")}))
    out.emplace_back("proportions/" + n + ".target.gz", w);
  return out;
}

std::vector<Vec3> morph_vertices(const Mpfb2Assets& a, const MacroSliders& s) {
  std::vector<Vec3> v = a.base_dm;
  for (const auto& [path, w] : macro_targets(s)) {
    const Target& t = a.target(path);
    for (size_t k = 0; k < t.index.size(); ++k) v[size_t(t.index[k])] += w * t.delta_dm[k];
  }
  return v;
}

}  // namespace psp::body
