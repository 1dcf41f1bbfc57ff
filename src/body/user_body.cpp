#include "body/user_body.h"

#include <fmt/format.h>

#include <cmath>

#include "body/kinematics.h"
#include "core/error.h"
#include "core/text_reader.h"

namespace psp::body {

bool BodySpec::validate(std::string* error) const {
  if (!(height_m >= 0.5 && height_m <= 2.5)) {
    if (error) *error = "height_m: must be within 0.5-2.5 m (50-250 cm)";
    return false;
  }
  if (age >= 0 && (age < 2 || age > 90 || (sex != 'm' && sex != 'f'))) {
    if (error) *error = "age: must be within 2-90 years, with sex m or f";
    return false;
  }
  return true;
}

UserBody make_body(const BodySpec& spec) {
  std::string err;
  if (!spec.validate(&err)) throw Error("body: " + err);
  UserBody b;
  if (spec.age < 0) {  // paper mode: lengths x k, masses x k^3 (docs/body.md)
    b.shape = scale_to_height(template_body(), spec.height_m);
    b.segments = template_segments_at(spec.height_m);
    b.describe =
        "template scaled to " + std::to_string(int(std::lround(spec.height_m * 100))) + " cm";
  } else {
    const ShapeSample s = shape_space_body(embedded_tables(), spec.age, spec.sex, spec.height_m);
    b.shape = s.shape;
    b.segments = segments_from_masses(s.shape, s.segment_mass);
    b.describe = fmt::format(
        "{} of {:.1f} y, {:.0f} cm",
        spec.sex == 'f' ? (spec.age < 16 ? "girl" : "woman") : (spec.age < 16 ? "boy" : "man"),
        spec.age, spec.height_m * 100);
  }
  const BoneLengths L = bone_lengths(b.shape);
  for (int k = 0; k < kNumBones; ++k) b.b[size_t(k)] = float(L[k]);
  return b;
}

namespace {
// A body file's numbers must be ones a human body can have (issue 16: head_top_m 1e300 hung the
// renderer, com / feet at 1e300 were accepted and tracked)
double bounded(double v, double lo, double hi, const std::string& where, const char* unit) {
  if (!(v >= lo && v <= hi))
    throw Error(fmt::format("{}: {} is outside {:g}..{:g} {}", where, v, lo, hi, unit));
  return v;
}

Vec3 vec3(const nlohmann::json& j, const std::string& where, double limit_m) {
  if (!j.is_array() || j.size() != 3) throw Error(where + ": 3 numbers expected");
  Vec3 v;
  for (int i = 0; i < 3; ++i)
    v[i] = bounded(j[size_t(i)].get<double>(), -limit_m, limit_m, where, "m");
  return v;
}
}  // namespace

UserBody load_body_file(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(TextFile::load(path).content());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
  return body_from_json(j, path);
}

UserBody body_from_json(const nlohmann::json& j, const std::string& path) {
  UserBody b;
  std::string field = "offsets_m";
  try {
    for (int k = 0; k < kNumJoints; ++k) {
      const char* n = kJointNames[size_t(k)];
      field = std::string("offsets_m.") + n;
      b.shape.offsets[size_t(k)] =
          vec3(j.at("offsets_m").at(n), path + ": " + field, k == 0 ? 2.0 : 1.0);
      field = std::string("segments.") + n;
      const auto& s = j.at("segments").at(n);
      SegmentInertia& g = b.segments[size_t(k)];
      g.mass = s.at("mass_kg").get<double>();
      g.com_j = vec3(s.at("com_m"), path + ": " + field + ".com_m", 1.0);
      const auto& I = s.at("inertia_kgm2");
      if (!I.is_array() || I.size() != 6)
        throw Error(path + ": " + field + ".inertia_kgm2: 6 numbers expected (xx yy zz xy xz yz)");
      double in[6];
      for (int i = 0; i < 6; ++i)
        in[i] = bounded(I[size_t(i)].get<double>(), i < 3 ? 0.0 : -50.0, 50.0,
                        path + ": " + field + ".inertia_kgm2", "kg m^2");
      g.inertia << in[0], in[3], in[4], in[3], in[1], in[5], in[4], in[5], in[2];
      if (!(g.mass > 0)) throw Error(path + ": " + field + ".mass_kg: must be positive");
      bounded(g.mass, 0, 150, path + ": " + field + ".mass_kg", "kg");
    }
    for (int s = 0; s < 2; ++s) {
      field = std::string("feet.") + (s ? "right" : "left");
      const auto& f = j.at("feet").at(s ? "right" : "left");
      b.shape.feet[size_t(s)].heel_j =
          vec3(f.at("heel_in_ankle_m"), path + ": " + field + ".heel_in_ankle_m", 0.5);
      b.shape.feet[size_t(s)].toe_j =
          vec3(f.at("toe_in_foot_m"), path + ": " + field + ".toe_in_foot_m", 0.5);
    }
    field = "head_top_m";
    b.shape.head_top =
        bounded(j.at("head_top_m").get<double>(), 0, 0.5, path + ": head_top_m", "m");
    field = "height_m";
    b.shape.height = bounded(j.at("height_m").get<double>(), 0.4, 2.5, path + ": height_m", "m");
    b.shape.name = j.value("name", std::string("body file"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + field + ": " + e.what());
  }
  std::string err;
  if (!b.shape.validate(&err)) throw Error(path + ": " + err);
  const BoneLengths L = bone_lengths(b.shape);
  for (int k = 0; k < kNumBones; ++k) b.b[size_t(k)] = float(L[k]);
  b.describe = fmt::format("{} ({:.0f} cm, from {})", b.shape.name, b.shape.height * 100, path);
  return b;
}

std::array<SegmentInertia, kNumJoints> segments_from_masses(
    const BodyShape& shape, const std::array<double, kNumJoints>& mass) {
  const BodyTables& t = embedded_tables();
  auto seg = t.template_segments;
  const BoneLengths b = bone_lengths(shape), b0 = bone_lengths(t.template_body.shape);
  const double k_all = shape.height / t.template_body.shape.height;
  for (int j = 0; j < kNumJoints; ++j) {
    // a segment's size follows its child bone (or the overall scale for leaves and the pelvis)
    double k = k_all;
    for (int c = 1; c < kNumJoints; ++c)
      if (kParents[size_t(c)] == j && b0[c - 1] > 1e-6) k = b[c - 1] / b0[c - 1];
    const double mr = seg[size_t(j)].mass > 0 ? mass[size_t(j)] / seg[size_t(j)].mass : 0;
    seg[size_t(j)].mass = mass[size_t(j)];
    seg[size_t(j)].com_j *= k;
    seg[size_t(j)].inertia *= mr * k * k;
  }
  return seg;
}

BodySpec choose_spec(const BodyChoice& c, const std::optional<BodySpec>& recorded,
                     bool template_if_unknown) {
  if (!c.body_file.empty()) throw Error("choose_spec: a body file is not a spec (use choose_body)");
  if (c.height_m > 0) return {c.height_m, c.age, c.sex};
  if (recorded) return *recorded;
  if (template_if_unknown) return {template_body().height, c.age, c.sex};
  throw Error(
      "--height CM is required (or --body FILE): the input does not say how tall its wearer is");
}

ChosenBody choose_body(const BodyChoice& c, const std::optional<BodySpec>& recorded,
                       bool template_if_unknown) {
  ChosenBody out;
  if (!c.body_file.empty()) {
    out.body = load_body_file(c.body_file);
    out.spec.height_m = out.body.shape.height;  // age unknown; sex as given
    out.spec.sex = c.sex;
    return out;
  }
  out.spec = choose_spec(c, recorded, template_if_unknown);
  out.body = make_body(out.spec);  // validates the spec
  return out;
}

nlohmann::json body_file_json(const BodyShape& shape,
                              const std::array<SegmentInertia, kNumJoints>& segments,
                              const std::string& source, const nlohmann::json& params,
                              const std::array<ImuSite, kImus>* sites) {
  nlohmann::json j;
  j["name"] = shape.name;
  j["source"] = source;
  j["params"] = params;
  j["height_m"] = shape.height;
  double mass = 0;
  for (const SegmentInertia& s : segments) mass += s.mass;
  j["mass_kg"] = mass;
  j["head_top_m"] = shape.head_top;
  const BoneLengths b = bone_lengths(shape);
  for (int k = 0; k < kNumJoints; ++k) {
    const char* n = kJointNames[size_t(k)];
    const Vec3& o = shape.offsets[size_t(k)];
    j["offsets_m"][n] = {o.x(), o.y(), o.z()};
    if (k > 0) j["bone_lengths_m"][n] = b[k - 1];
    const Vec3& c = segments[size_t(k)].com_j;
    const Mat3& I = segments[size_t(k)].inertia;
    j["segments"][n] = {{"mass_kg", segments[size_t(k)].mass},
                        {"com_m", {c.x(), c.y(), c.z()}},
                        {"inertia_kgm2", {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)}}};
  }
  for (int s = 0; s < 2; ++s) {
    const auto& f = shape.feet[size_t(s)];
    j["feet"][s ? "right" : "left"] = {
        {"heel_in_ankle_m", {f.heel_j.x(), f.heel_j.y(), f.heel_j.z()}},
        {"toe_in_foot_m", {f.toe_j.x(), f.toe_j.y(), f.toe_j.z()}}};
  }
  if (sites)
    for (int k = 0; k < kImus; ++k) {
      const ImuSite& s = (*sites)[size_t(k)];
      j["imu_sites"][kImuNames[size_t(k)]] = {
          {"vertex", s.vertex},
          {"joint", kJointNames[size_t(s.joint)]},
          {"offset_m", {s.offset_j.x(), s.offset_j.y(), s.offset_j.z()}}};
    }
  return j;
}

BodyModel mesh_body(const Mpfb2Assets& assets, const BodySpec& spec) {
  BodyParams p;
  if (spec.age < 0) {  // paper mode: the template (docs/body.md) scaled by k
    p.age_years = 30;
    p.sex = 'm';
    p.height_cm = template_body().height * 100;
    BodyModel m = build_body(assets, p);
    const double k = spec.height_m / m.shape.height;
    for (Vec3& v : m.mesh.rest) v *= k;
    m.shape = scale_to_height(m.shape, spec.height_m);
    return m;
  }
  p.age_years = spec.age;
  p.sex = spec.sex;
  p.height_cm = spec.height_m * 100;
  return build_body(assets, p);
}

}  // namespace psp::body
