// psp body: a body of any age, sex and height. Prints height, bone lengths b, mass and segment
// masses; writes OBJ / PNG (rest, or posed by a motion frame) / JSON.
//   realistic mode: full MPFB2 when the data folder is there, else the embedded shape space;
//   paper mode: the template scaled uniformly to the height (paper Eq. 1).
#include <fmt/format.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/psp/commands.h"
#include "body/body_model.h"
#include "body/body_tables.h"
#include "body/growth.h"
#include "body/imu_sites.h"
#include "body/mass_properties.h"
#include "body/skinning.h"
#include "body/user_body.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "io/data_dir.h"
#include "io/obj.h"
#include "render/mesh_render.h"
#include "retarget/motion_file.h"

namespace psp::apps {

namespace {

struct BodyArgs {
  body::BodyParams params;
  std::string sex = "m", mode = "realistic", obj, png, json, data, motion;
  int frame = 0;
};

char parse_sex(const std::string& s) {
  if (s == "f" || s == "female") return 'f';
  if (s == "m" || s == "male") return 'm';
  throw Error("--sex: expected f or m, got '" + s + "'");
}

// what the command found out about the body, whichever way it was made
struct Result {
  body::BodyShape shape;
  std::array<double, body::kNumJoints> segment_mass{};
  std::array<body::SegmentInertia, body::kNumJoints> segments{};
  double mass = 0;
  std::string source;                    // "mpfb2", "shape space", "template x k"
  std::optional<body::BodyModel> model;  // when a mesh exists
  double cdc_weight = 0;
};

void fill_masses(Result& r, const std::array<body::SegmentInertia, body::kNumJoints>& segs) {
  r.mass = 0;
  r.segments = segs;
  for (int j = 0; j < body::kNumJoints; ++j) {
    r.segment_mass[size_t(j)] = segs[size_t(j)].mass;
    r.mass += segs[size_t(j)].mass;
  }
}

std::optional<std::string> data_dir(const std::string& explicit_dir) {
  try {
    return io::resolve_data_dir(explicit_dir);
  } catch (const Error&) {
    if (!explicit_dir.empty()) throw;
    return std::nullopt;
  }
}

Result make_result(const BodyArgs& a) {
  std::string err;
  if (!a.params.validate(&err)) throw Error(err);
  const auto dir = data_dir(a.data);
  Result r;
  if (dir && a.mode != "paper")
    r.cdc_weight = body::GrowthTables::load(*dir + "/anthropometry/cdc-growth-2000")
                       .weight_kg(a.params.sex, std::min(a.params.age_years, 20.0));
  if (a.mode == "paper") {
    if (a.params.height_cm <= 0) throw Error("--mode paper needs --height CM (paper Eq. 1)");
    const double h = a.params.height_cm / 100;
    r.shape = body::scale_to_height(body::template_body(), h);
    fill_masses(r, body::template_segments_at(h));
    r.source = fmt::format("template x {:.4f} (paper Eq. 1)", h / body::template_body().height);
    if (dir) {  // the template's mesh, scaled like its bones
      body::BodyModel m =
          body::mesh_body(*body::Mpfb2Assets::load(*dir + "/body/mpfb2"), {h, -1, 'm'});
      m.shape = r.shape;
      r.model = std::move(m);
    }
    return r;
  }
  if (a.mode != "realistic")
    throw Error("--mode: expected paper or realistic, got '" + a.mode + "'");
  if (!dir) {
    if (a.params.weight_kg > 0)
      throw Error("--weight needs the MPFB2 data (--data DIR or PSP_DATA_DIR)");
    const body::ShapeSample s = body::shape_space_body(body::embedded_tables(), a.params.age_years,
                                                       a.params.sex, a.params.height_cm / 100);
    r.shape = s.shape;
    // centres of mass and inertias as the physics derives them for a body without a mesh
    fill_masses(r, body::segments_from_masses(s.shape, s.segment_mass));
    r.source =
        "embedded shape space (no data folder: no mesh; inertias scaled from the template's)";
    return r;
  }
  const auto assets = body::Mpfb2Assets::load(*dir + "/body/mpfb2");
  body::BodyModel m = body::build_body(*assets, a.params);
  const body::MassProperties mp = body::mass_properties(m.mesh, m.shape);
  r.shape = m.shape;
  fill_masses(r, mp.segments);
  r.source = fmt::format(
      "MPFB2 (sliders: age {:.4f}, height {:.4f}, weight {:.4f}; residual scale {:.4f})",
      m.sliders.age, m.sliders.height, m.sliders.weight, m.residual_scale);
  if (a.params.weight_kg > 0 && (m.sliders.weight < 1e-6 || m.sliders.weight > 1 - 1e-6))
    std::fprintf(stderr,
                 "psp body: the weight slider is at its limit; MPFB2 cannot reach %.1f kg at this "
                 "age and height\n",
                 a.params.weight_kg);
  r.model = std::move(m);
  return r;
}

void print(const Result& r) {
  std::printf("body        %s\nsource      %s\nheight      %.4f m\n", r.shape.name.c_str(),
              r.source.c_str(), r.shape.height);
  const body::BoneLengths b = body::bone_lengths(r.shape);
  std::printf("bones b (m)");
  for (int k = 1; k < body::kNumJoints; ++k)
    std::printf("%s %-10s %.4f", k % 4 == 1 ? "\n           " : "", body::kJointNames[size_t(k)],
                b[k - 1]);
  std::printf("\nmass        %.2f kg", r.mass);
  if (r.cdc_weight > 0)
    std::printf(" (CDC P50 weight for the age: %.1f kg, %+.0f%%)", r.cdc_weight,
                100 * (r.mass / r.cdc_weight - 1));
  std::printf("\nsegments (kg)");
  for (int k = 0; k < body::kNumJoints; ++k)
    std::printf("%s %-10s %.3f", k % 4 == 0 ? "\n           " : "", body::kJointNames[size_t(k)],
                r.segment_mass[size_t(k)]);
  std::printf("\n");
}

nlohmann::json to_json(const Result& r, const BodyArgs& a) {
  const nlohmann::json params = {{"age_years", a.params.age_years},
                                 {"sex", std::string(1, a.params.sex)},
                                 {"height_cm", a.params.height_cm},
                                 {"weight_kg", a.params.weight_kg},
                                 {"mode", a.mode}};
  if (!r.model) return body::body_file_json(r.shape, r.segments, r.source, params);
  const auto sites = body::imu_sites(*r.model, body::embedded_tables().imu_vertices);
  return body::body_file_json(r.shape, r.segments, r.source, params, &sites);
}

void run_body(BodyArgs& a) {
  a.params.sex = parse_sex(a.sex);
  const Result r = make_result(a);
  print(r);
  if ((!a.obj.empty() || !a.png.empty()) && !r.model)
    throw Error("--obj / --png need the MPFB2 mesh: give --data DIR or set PSP_DATA_DIR");
  std::vector<Vec3> verts;
  if (r.model) {
    verts = r.model->mesh.rest;
    if (!a.motion.empty()) {  // pose the mesh with one frame of a motion retargeted onto this body
      retarget::MotionLoadParams lp;
      lp.body = &r.model->shape;
      const body::Motion mo = retarget::load_motion(a.motion, lp);
      if (a.frame < 0 || a.frame >= mo.n_frames())
        throw Error(
            fmt::format("--frame {} outside the motion's {} frames", a.frame, mo.n_frames()));
      Vec3 root = mo.root_w[size_t(a.frame)];
      root.x() = root.z() = 0;  // centred for the picture
      body::pose_mesh(*r.model, mo.frame(a.frame), root, verts);
    }
  }
  if (!a.obj.empty()) io::write_obj(a.obj, verts, r.model->mesh.faces, r.shape.name);
  if (!a.png.empty())
    render::render_meshes_png({{verts, &r.model->mesh.faces, r.shape.name}}, a.png);
  if (!a.json.empty()) {
    write_text_file(a.json, to_json(r, a).dump(2) + "\n");
  }
}

}  // namespace

void add_body(CLI::App& app) {
  auto a = std::make_shared<BodyArgs>();
  CLI::App* cmd =
      app.add_subcommand("body", "make a body of any age, sex and height and describe it");
  cmd->add_option("--age", a->params.age_years, "age in years (1..90)")->capture_default_str();
  cmd->add_option("--sex", a->sex, "f or m")->capture_default_str();
  cmd->add_option("--height", a->params.height_cm,
                  "stature in cm (default: MPFB2's own for the age and sex)");
  cmd->add_option("--weight", a->params.weight_kg,
                  "body mass in kg: solves MakeHuman's weight slider");
  cmd->add_option("--muscle", a->params.muscle, "MakeHuman muscle slider 0..1")
      ->capture_default_str();
  cmd->add_option("--weight-slider", a->params.weight, "MakeHuman weight slider 0..1")
      ->capture_default_str();
  cmd->add_option("--mode", a->mode,
                  "realistic (MPFB2 by age/sex/height) or paper (template scaled, Eq. 1)")
      ->capture_default_str();
  cmd->add_option("--obj", a->obj, "write the mesh as OBJ (rest T-pose, or posed with --motion)");
  cmd->add_option("--png", a->png, "render the mesh, front and side");
  cmd->add_option("--motion", a->motion,
                  "pose the mesh with a frame of this motion (BVH/AMC), retargeted onto the body");
  cmd->add_option("--frame", a->frame, "the frame of --motion (at 60 Hz)")->capture_default_str();
  cmd->add_option("--json", a->json,
                  "write height, offsets, bone lengths, segment masses/COM/inertia, IMU sites");
  cmd->add_option("--data", a->data, "data folder (default $PSP_DATA_DIR or ../shared/data)");
  cmd->callback([a] { run_body(*a); });
}

}  // namespace psp::apps
