#include "pipeline/tracker.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "body/kinematics.h"
#include "core/error.h"
#include "io/text_reader.h"
#include "physics/physics_model.h"

namespace psp::pipeline {

namespace {

constexpr double kDt = 1.0 / 60;  // the networks' rate (digest 0)
constexpr double kMaxStep = 0.5;  // m per frame: beyond any human root speed (30 m/s)

// pelvis height that puts the lowest heel / toe point of a pose on the floor
double standing_height(const body::BodyShape& shape, const Mat3* R_local) {
  body::FkFrame fk;
  body::forward_kinematics(shape, R_local, Vec3::Zero(), fk);
  double low = 0;
  for (const Vec3& p : body::foot_points_w(shape, fk)) low = std::min(low, p.y());
  return -low;
}

bool finite(const physics::FrameOutput& o) {
  if (!o.root_w.allFinite()) return false;
  for (const Mat3& R : o.R_local)
    if (!R.allFinite()) return false;
  return true;
}

}  // namespace

Method parse_method(const std::string& n) {
  if (n == "pip") return Method::pip;
  if (n == "pnp") return Method::pnp;
  if (n == "pnp+r") return Method::pnp_r;
  if (n == "psp") return Method::psp;
  throw Error("--method: '" + n + "' is not one of pip, pnp, pnp+r, psp");
}

const char* method_name(Method m) {
  switch (m) {
    case Method::pip: return "pip";
    case Method::pnp: return "pnp";
    case Method::pnp_r: return "pnp+r";
    case Method::psp: return "psp";
  }
  return "?";
}

bool BodySpec::validate(std::string* error) const {
  if (!(height_m >= 0.5 && height_m <= 2.5)) {
    if (error) *error = "height must be within 50-250 cm";
    return false;
  }
  if (age >= 0 && (age < 2 || age > 90 || (sex != 'm' && sex != 'f'))) {
    if (error) *error = "age must be within 2-90 years and sex m or f";
    return false;
  }
  return true;
}

TrackerBody make_body(const BodySpec& spec) {
  std::string err;
  if (!spec.validate(&err)) throw Error("body: " + err);
  TrackerBody b;
  if (spec.age < 0) {  // paper mode: lengths x k, masses x k^3 (docs/body.md)
    b.shape = body::scale_to_height(body::template_body(), spec.height_m);
    b.segments = body::template_segments_at(spec.height_m);
    b.describe = "template scaled to " + std::to_string(int(std::lround(spec.height_m * 100))) + " cm";
  } else {
    const body::ShapeSample s = body::shape_space_body(body::embedded_tables(), spec.age, spec.sex, spec.height_m);
    b.shape = s.shape;
    b.segments = physics::segments_from_masses(s.shape, s.segment_mass);
    b.describe = fmt::format("{} of {:.1f} y, {:.0f} cm", spec.sex == 'f' ? (spec.age < 16 ? "girl" : "woman") : (spec.age < 16 ? "boy" : "man"),
                             spec.age, spec.height_m * 100);
  }
  const body::BoneLengths L = body::bone_lengths(b.shape);
  for (int k = 0; k < body::kNumBones; ++k) b.b[size_t(k)] = float(L[k]);
  return b;
}

namespace {
// A body file's numbers must be ones a human body can have (issue 16: head_top_m 1e300 hung the
// renderer, com / feet at 1e300 were accepted and tracked)
double bounded(double v, double lo, double hi, const std::string& where, const char* unit) {
  if (!(v >= lo && v <= hi)) throw Error(fmt::format("{}: {} is outside {:g}..{:g} {}", where, v, lo, hi, unit));
  return v;
}

Vec3 vec3(const nlohmann::json& j, const std::string& where, double limit_m) {
  if (!j.is_array() || j.size() != 3) throw Error(where + ": 3 numbers expected");
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = bounded(j[size_t(i)].get<double>(), -limit_m, limit_m, where, "m");
  return v;
}
}  // namespace

TrackerBody load_body_file(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(io::TextFile::load(path).content());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
  TrackerBody b;
  std::string field = "offsets_m";
  try {
    for (int k = 0; k < body::kNumJoints; ++k) {
      const char* n = body::kJointNames[size_t(k)];
      field = std::string("offsets_m.") + n;
      b.shape.offsets[size_t(k)] = vec3(j.at("offsets_m").at(n), path + ": " + field, k == 0 ? 2.0 : 1.0);
      field = std::string("segments.") + n;
      const auto& s = j.at("segments").at(n);
      body::SegmentInertia& g = b.segments[size_t(k)];
      g.mass = s.at("mass_kg").get<double>();
      g.com_j = vec3(s.at("com_m"), path + ": " + field + ".com_m", 1.0);
      const auto& I = s.at("inertia_kgm2");
      if (!I.is_array() || I.size() != 6) throw Error(path + ": " + field + ".inertia_kgm2: 6 numbers expected (xx yy zz xy xz yz)");
      double in[6];
      for (int i = 0; i < 6; ++i) in[i] = bounded(I[size_t(i)].get<double>(), i < 3 ? 0.0 : -50.0, 50.0, path + ": " + field + ".inertia_kgm2", "kg m^2");
      g.inertia << in[0], in[3], in[4], in[3], in[1], in[5], in[4], in[5], in[2];
      if (!(g.mass > 0)) throw Error(path + ": " + field + ".mass_kg: must be positive");
      bounded(g.mass, 0, 150, path + ": " + field + ".mass_kg", "kg");
    }
    for (int s = 0; s < 2; ++s) {
      field = std::string("feet.") + (s ? "right" : "left");
      const auto& f = j.at("feet").at(s ? "right" : "left");
      b.shape.feet[size_t(s)].heel_j = vec3(f.at("heel_in_ankle_m"), path + ": " + field + ".heel_in_ankle_m", 0.5);
      b.shape.feet[size_t(s)].toe_j = vec3(f.at("toe_in_foot_m"), path + ": " + field + ".toe_in_foot_m", 0.5);
    }
    field = "head_top_m";
    b.shape.head_top = bounded(j.at("head_top_m").get<double>(), 0, 0.5, path + ": head_top_m", "m");
    field = "height_m";
    b.shape.height = bounded(j.at("height_m").get<double>(), 0.4, 2.5, path + ": height_m", "m");
    b.shape.name = j.value("name", std::string("body file"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + field + ": " + e.what());
  }
  std::string err;
  if (!b.shape.validate(&err)) throw Error(path + ": " + err);
  const body::BoneLengths L = body::bone_lengths(b.shape);
  for (int k = 0; k < body::kNumBones; ++k) b.b[size_t(k)] = float(L[k]);
  b.describe = fmt::format("{} ({:.0f} cm, from {})", b.shape.name, b.shape.height * 100, path);
  return b;
}

std::shared_ptr<const TrackerNetworks> load_networks(const std::string& dir, Method method) {
  auto n = std::make_shared<TrackerNetworks>();
  n->method = method;
  n->estimator = nn::load_estimator(dir, method == Method::pip ? nn::EstimatorKind::pip : nn::EstimatorKind::pnp);
  if (method == Method::pnp_r || method == Method::psp) {
    n->ra = nn::load_fast_net((std::filesystem::path(dir) / "ra.npz").string());
    n->rv = nn::load_fast_net((std::filesystem::path(dir) / "rv.npz").string());
  }
  return n;
}

TrackerModel::TrackerModel(const std::string& dir, const TrackerBody& body, const TrackerParams& p)
    : TrackerModel(load_networks(dir, p.method), body, p) {}

TrackerModel::TrackerModel(std::shared_ptr<const TrackerNetworks> nets, const TrackerBody& body, const TrackerParams& p)
    : params_(p), body_(body), nets_(std::move(nets)) {
  std::string err;
  if (!p.optimizer.validate(&err)) throw Error("physics parameters: " + err);
  if (!nets_ || nets_->method != p.method) throw Error("tracker: the networks were loaded for another method");
  if (p.physics) {
    if (p.method == Method::psp) phys_ = std::make_unique<physics::PhysicsModel>(body.shape, body.segments);
    else phys_ = std::make_unique<physics::PhysicsModel>(body::template_body(), body::template_segments_at(body::template_body().height));
  }
}

TrackerModel::~TrackerModel() = default;
TrackerState::TrackerState() = default;
TrackerState::~TrackerState() = default;
TrackerState::TrackerState(TrackerState&&) noexcept = default;

TrackerState make_state(const TrackerModel& m) {
  TrackerState s;
  s.est = nn::make_state(m.estimator());
  if (m.retargets()) {
    s.ra = nn::make_state(m.ra());
    s.rv = nn::make_state(m.rv());
  }
  if (m.physics()) s.opt = std::make_unique<physics::OptimizerState>(*m.physics());
  tracker_reset(m, s);
  return s;
}

void tracker_reset(const TrackerModel& m, TrackerState& s, const Mat3* R_local, const Vec3& root_xz) {
  std::array<Mat3, body::kNumJoints> R;
  R.fill(Mat3::Identity());
  if (R_local) std::copy(R_local, R_local + body::kNumJoints, R.begin());
  nn::estimator_reset(m.estimator(), s.est, R.data());
  if (m.retargets()) {
    nn::fast_reset(m.ra(), s.ra);
    nn::fast_reset(m.rv(), s.rv);
  }
  if (s.opt) physics::optimizer_reset(*m.physics(), *s.opt, R.data(), root_xz);
  s.root_w = Vec3(root_xz.x(), standing_height(m.body().shape, R.data()), root_xz.z());
  s.frames = 0;
}

void tracker_step(const TrackerModel& m, TrackerState& s, const nn::ImuFrame& f, TrackerOutput& out) {
  s.frame = f;
  if (m.retargets()) {  // R_a: the accelerations the template would measure (paper Sec. 3.1)
    for (int i = 0; i < nn::kImus; ++i)
      for (int k = 0; k < 3; ++k) s.x[size_t(3 * i + k)] = float(f.acc_m[size_t(i)][k]) / nn::kRaAccScale;
    std::copy(m.body().b.begin(), m.body().b.end(), s.x.begin() + 18);
    bool ok = true;
    for (int k = 0; k < 18; ++k) ok = ok && std::isfinite(s.x[size_t(k)]);
    if (ok) {  // a non-finite sample goes on unchanged: the estimator holds it (nn/estimator.h)
      nn::fast_step(m.ra(), s.ra, s.x.data(), s.y.data());
      for (int i = 0; i < nn::kImus; ++i)
        for (int k = 0; k < 3; ++k) s.frame.acc_m[size_t(i)][k] = double(s.y[size_t(3 * i + k)]) * nn::kRaAccScale;
    }
  }
  nn::EstimatorOutput e;
  nn::estimator_step(m.estimator(), s.est, s.frame, e);
  out.contact = e.contact;
  out.vel_w = e.vel_w;
  const Mat3& R_root = e.R_local[0];
  if (m.retargets()) {  // R_v: the template's joint velocities to the user's body (paper Sec. 3.3)
    for (int j = 0; j < body::kNumJoints; ++j) {
      const Vec3 v = R_root.transpose() * e.vel_w[size_t(j)] / double(nn::kRvVelScale);
      for (int k = 0; k < 3; ++k) s.x[size_t(3 * j + k)] = float(v[k]);
    }
    std::copy(m.body().b.begin(), m.body().b.end(), s.x.begin() + 72);
    nn::fast_step(m.rv(), s.rv, s.x.data(), s.y.data());
    for (int j = 0; j < body::kNumJoints; ++j)
      out.vel_w[size_t(j)] = R_root * Vec3(s.y[size_t(3 * j)], s.y[size_t(3 * j + 1)], s.y[size_t(3 * j + 2)]) * double(nn::kRvVelScale);
  }
  ++s.frames;
  if (s.opt) {
    physics::FrameInput in;
    in.R_local_ref = e.R_local.data();
    in.v_ref = &out.vel_w;
    in.contact[0] = e.contact[0];
    in.contact[1] = e.contact[1];
    physics::FrameOutput po;
    physics::optimizer_step(*m.physics(), m.params().optimizer, *s.opt, in, po);
    // a diverging simulation (non-finite, or faster than 30 m/s) falls back like a failed one
    if (finite(po) && (po.root_w - s.root_w).norm() < kMaxStep) {
      out.R_local = po.R_local;
      out.root_w = po.root_w;
      out.grf_w = po.grf;
      s.root_w = po.root_w;
      return;
    }
    ++s.physics_fallbacks;  // keep going on the estimator's pose at the last position
    physics::optimizer_reset(*m.physics(), *s.opt, e.R_local.data(), Vec3(s.root_w.x(), 0, s.root_w.z()));
  } else {
    const Vec3 v = out.vel_w[0];
    if (v.allFinite()) s.root_w += v * kDt;
    // the floor: no point below it, and a supporting foot on it
    body::FkFrame fk;
    body::forward_kinematics(m.body().shape, e.R_local.data(), s.root_w, fk);
    double low = 1e9;
    for (const Vec3& p : body::foot_points_w(m.body().shape, fk)) low = std::min(low, p.y());
    if (low < 0 || (m.params().floor_contact && std::max(e.contact[0], e.contact[1]) > 0.5)) s.root_w.y() -= low;
  }
  out.R_local = e.R_local;
  out.root_w = s.root_w;
  out.grf_w = {Vec3::Zero(), Vec3::Zero()};
}

}  // namespace psp::pipeline
