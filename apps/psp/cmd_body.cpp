// psp body: a body of any age, sex and height; prints height, bone lengths b (and masses), writes
// OBJ / PNG / JSON. psp body lineup: several bodies side by side at true scale.
#include <fmt/format.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/psp/commands.h"
#include "body/body_model.h"
#include "body/growth.h"
#include "body/mass_properties.h"
#include "core/error.h"
#include "io/data_dir.h"
#include "io/obj.h"
#include "viz/mesh_render.h"

namespace psp::apps {

namespace {

struct BodyArgs {
  body::BodyParams params;
  std::string sex = "m", mode = "realistic", obj, png, json, data;
};

std::shared_ptr<const body::Mpfb2Assets> load_assets(const std::string& data) {
  return body::Mpfb2Assets::load(io::resolve_data_dir(data) + "/body/mpfb2");
}

char parse_sex(const std::string& s) {
  if (s == "f" || s == "female") return 'f';
  if (s == "m" || s == "male") return 'm';
  throw Error("--sex: expected f or m, got '" + s + "'");
}

nlohmann::json shape_json(const body::BodyShape& s) {
  nlohmann::json j;
  j["name"] = s.name;
  j["height_m"] = s.height;
  const body::BoneLengths b = body::bone_lengths(s);
  for (int k = 1; k < body::kNumJoints; ++k) j["bone_lengths_m"][body::kJointNames[size_t(k)]] = b[k - 1];
  for (int k = 0; k < body::kNumJoints; ++k) {
    const Vec3& o = s.offsets[size_t(k)];
    j["offsets_m"][body::kJointNames[size_t(k)]] = {o.x(), o.y(), o.z()};
  }
  j["head_top_m"] = s.head_top;
  return j;
}

void print_shape(const body::BodyShape& s) {
  std::printf("body        %s\n", s.name.c_str());
  std::printf("height      %.4f m\n", s.height);
  const body::BoneLengths b = body::bone_lengths(s);
  std::printf("bones b (m)");
  for (int k = 1; k < body::kNumJoints; ++k)
    std::printf("%s %s %.4f", k % 4 == 1 ? "\n           " : "", body::kJointNames[size_t(k)], b[k - 1]);
  std::printf("\n");
}

void run_body(BodyArgs& a) {
  a.params.sex = parse_sex(a.sex);
  if (a.mode == "paper") {
    if (a.params.height_cm <= 0) throw Error("--mode paper needs --height CM (paper Eq. 1)");
    std::string err;
    body::BodyParams check = a.params;
    if (!check.validate(&err)) throw Error(err);
    const body::BodyShape s = body::scale_to_height(body::template_body(), a.params.height_cm / 100);
    print_shape(s);
    if (!a.obj.empty() || !a.png.empty()) throw Error("--obj/--png need --mode realistic (the template has no mesh yet)");
    if (!a.json.empty()) std::ofstream(a.json) << shape_json(s).dump(2) << "\n";
    return;
  }
  if (a.mode != "realistic") throw Error("--mode: expected paper or realistic, got '" + a.mode + "'");
  const auto assets = load_assets(a.data);
  const body::BodyModel m = body::build_body(*assets, a.params);
  print_shape(m.shape);
  std::printf("sliders     age %.4f gender %.0f height %.4f weight %.4f (residual scale %.4f)\n", m.sliders.age,
              m.sliders.gender, m.sliders.height, m.sliders.weight, m.residual_scale);
  if (a.params.weight_kg > 0 && (m.sliders.weight < 1e-6 || m.sliders.weight > 1 - 1e-6))
    std::fprintf(stderr, "psp body: the weight slider is at its limit; MPFB2 cannot reach %.1f kg at this age and height\n",
                 a.params.weight_kg);
  const body::MassProperties mp = body::mass_properties(m.mesh, m.shape);
  const body::GrowthTables cdc = body::GrowthTables::load(io::resolve_data_dir(a.data) + "/anthropometry/cdc-growth-2000");
  const double p50 = cdc.weight_kg(a.params.sex, std::min(a.params.age_years, 20.0));
  std::printf("mass        %.2f kg (voxel volume %.5f m3, surface volume %.5f m3, x 985 kg/m3; CDC P50 weight at %g y: %.1f kg, %+.0f%%)\n", mp.mass,
              mp.volume_m3, body::mesh_volume(m.mesh.rest, m.mesh.faces), std::min(a.params.age_years, 20.0), p50, 100 * (mp.mass / p50 - 1));
  const auto g = body::group_mass_percent(mp);
  std::printf("segments %%  ");
  for (int k = 0; k < body::kNumGroups; ++k) std::printf(" %s %.1f", body::segment_group_name(body::SegmentGroup(k)), g[size_t(k)]);
  std::printf("\n");
  if (!a.obj.empty()) io::write_obj(a.obj, m.mesh.rest, m.mesh.faces, m.shape.name);
  if (!a.png.empty()) {
    viz::MeshView v{m.mesh.rest, &m.mesh.faces, m.shape.name};
    viz::render_meshes_png({v}, a.png);
  }
  if (!a.json.empty()) {
    nlohmann::json j = shape_json(m.shape);
    j["params"] = {{"age_years", a.params.age_years}, {"sex", std::string(1, a.params.sex)},
                   {"height_cm", a.params.height_cm}};
    j["sliders"] = {{"age", m.sliders.age}, {"gender", m.sliders.gender}, {"height", m.sliders.height},
                    {"residual_scale", m.residual_scale}};
    std::ofstream f(a.json);
    if (!f) throw Error(a.json + ": cannot write");
    f << j.dump(2) << "\n";
  }
}

}  // namespace

void add_body(CLI::App& app) {
  auto a = std::make_shared<BodyArgs>();
  CLI::App* cmd = app.add_subcommand("body", "make a body of any age, sex and height (MPFB2) and describe it");
  cmd->add_option("--age", a->params.age_years, "age in years (1..90)")->capture_default_str();
  cmd->add_option("--sex", a->sex, "f or m")->capture_default_str();
  cmd->add_option("--height", a->params.height_cm, "stature in cm (default: MPFB2's for the age and sex)");
  cmd->add_option("--muscle", a->params.muscle, "MakeHuman muscle slider 0..1")->capture_default_str();
  cmd->add_option("--weight", a->params.weight_kg, "body mass in kg: solves the weight slider");
  cmd->add_option("--weight-slider", a->params.weight, "MakeHuman weight slider 0..1")->capture_default_str();
  cmd->add_option("--mode", a->mode, "paper (template scaled by height, Eq. 1) or realistic (MPFB2)")->capture_default_str();
  cmd->add_option("--obj", a->obj, "write the rest mesh (T-pose) as OBJ");
  cmd->add_option("--png", a->png, "render the rest mesh (front and side)");
  cmd->add_option("--json", a->json, "write height, bone lengths and offsets as JSON");
  cmd->add_option("--data", a->data, "data folder (default $PSP_DATA_DIR or ../shared/data)");
  cmd->callback([a] { run_body(*a); });
}

}  // namespace psp::apps
