// psp body-report: the body model against growth data. For ages 2..40, both sexes, at CDC P50
// stature: measured height, head/leg/arm proportions, mass against CDC P50 weight, segment
// masses against Jensen (children) and Zatsiorsky-Seluyanov (adults); a lineup picture.
#include <fmt/format.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/psp/commands.h"
#include "body/body_model.h"
#include "body/growth.h"
#include "body/mass_properties.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "io/data_dir.h"
#include "render/mesh_render.h"

namespace psp::apps {

namespace {

struct ReportArgs {
  std::string data, json, png;
  std::vector<double> ages = {2, 4, 6, 8, 10, 14, 20, 40};
  std::vector<double> lineup = {3, 6, 10, 30};
};

// arm length: shoulder joint to the fingertip, in the T-pose (mean of sides)
double arm_length(const body::BodyModel& m) {
  const auto J = m.shape.rest_positions();
  double xl = -1e9, xr = 1e9;
  for (const Vec3& v : m.mesh.rest) {
    xl = std::max(xl, v.x());
    xr = std::min(xr, v.x());
  }
  return 0.5 * ((xl - J[body::kLShoulder].x()) + (J[body::kRShoulder].x() - xr));
}

// reference segment percentages: Jensen (6, 12, 15, 18 y) for children, Zatsiorsky-Seluyanov adults
std::pair<std::string, std::array<double, body::kNumGroups>> reference_percent(
    const std::string& bsp, double age, char sex) {
  std::string file;
  if (age < 9)
    file = "jensen1989-6yr";
  else if (age < 13.5)
    file = "jensen1986-12yr";
  else if (age < 16.5)
    file = "jensen1986-15yr";
  else if (age < 19)
    file = "jensen1989-18yr";
  else
    file = sex == 'm' ? "zats-selu1979m" : "zats-selu1979f";
  const std::string path = bsp + "/scaled-mass/" + file + ".csv";
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  std::array<double, body::kNumGroups> out{};
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const size_t c1 = line.find(','), c2 = line.find(',', c1 + 1);
    if (c1 == std::string::npos || c2 == std::string::npos) continue;
    const std::string name = line.substr(0, c1);
    const double rescaled = std::stod(line.substr(c2 + 1));
    for (int k = 0; k < body::kNumGroups; ++k)
      if (name == body::segment_group_name(body::SegmentGroup(k))) out[size_t(k)] = rescaled;
    // the female Zatsiorsky-Seluyanov table splits the trunk into thorax, abdomen and pelvis
    if (name == "thorax" || name == "abdo" || name == "pelvis")
      out[size_t(body::SegmentGroup::kTrunk)] += rescaled;
  }
  return {file, out};
}

void run_report(const ReportArgs& a) {
  const std::string data = io::resolve_data_dir(a.data);
  const auto assets = body::Mpfb2Assets::load(data + "/body/mpfb2");
  const auto cdc = body::GrowthTables::load(data + "/anthropometry/cdc-growth-2000");
  const std::string bsp = data + "/anthropometry/body-segment-parameters";
  nlohmann::json J = nlohmann::json::array();
  std::printf(
      "| age (y) | sex | CDC P50 stature (cm) | measured (cm) | head/height | leg/height | "
      "arm/height | "
      "mass (kg) | CDC P50 weight (kg) | mass diff | head+neck %% (ref) | trunk %% (ref) | thigh "
      "%% (ref) | ref |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (double age : a.ages)
    for (char sex : {'f', 'm'}) {
      body::BodyParams p;
      p.age_years = age;
      p.sex = sex;
      p.height_cm = cdc.stature_cm(sex, std::min(age, 20.0));
      const body::BodyModel m = body::build_body(*assets, p);
      const body::MassProperties mp = body::mass_properties(m.mesh, m.shape);
      const double wt = cdc.weight_kg(sex, std::min(age, 20.0));
      const auto g = body::group_mass_percent(mp);
      const auto [ref_name, ref] = reference_percent(bsp, age, sex);
      const auto Jr = m.shape.rest_positions();
      const double H = m.shape.height;
      const double leg = 0.5 * (Jr[body::kLHip].y() + Jr[body::kRHip].y());
      const double hh = body::measure_head_height(m), arm = arm_length(m);
      std::printf(
          "| %g | %c | %.1f | %.2f | 1/%.2f | %.3f | %.3f | %.1f | %.1f | %+.0f%% | %.1f (%.1f) | "
          "%.1f (%.1f) | %.1f (%.1f) | %s |\n",
          age, sex, p.height_cm, 100 * H, H / hh, leg / H, arm / H, mp.mass, wt,
          100 * (mp.mass / wt - 1), g[0], ref[0], g[1], ref[1], g[5], ref[5], ref_name.c_str());
      nlohmann::json row = {{"age", age},
                            {"sex", std::string(1, sex)},
                            {"cdc_stature_cm", p.height_cm},
                            {"measured_cm", 100 * H},
                            {"head_over_height", hh / H},
                            {"leg_over_height", leg / H},
                            {"arm_over_height", arm / H},
                            {"mass_kg", mp.mass},
                            {"cdc_weight_kg", wt},
                            {"odd_voxel_columns", mp.odd_columns},
                            {"reference", ref_name}};
      for (int k = 0; k < body::kNumGroups; ++k) {
        row["segment_percent"][body::segment_group_name(body::SegmentGroup(k))] = g[size_t(k)];
        row["reference_percent"][body::segment_group_name(body::SegmentGroup(k))] = ref[size_t(k)];
      }
      J.push_back(row);
    }
  if (!a.json.empty()) {
    write_text_file(a.json, J.dump(1) + "\n");
  }
  if (!a.png.empty()) {
    std::vector<body::BodyModel> models;
    for (double age : a.lineup) {
      body::BodyParams p;
      p.age_years = age;
      p.sex = 'm';
      p.height_cm = cdc.stature_cm('m', std::min(age, 20.0));
      models.push_back(body::build_body(*assets, p));
    }
    std::vector<render::MeshView> views;
    for (size_t i = 0; i < models.size(); ++i)
      views.push_back(
          {models[i].mesh.rest, &models[i].mesh.faces,
           fmt::format("{:g} y, {:.0f} cm", a.lineup[i], 100 * models[i].shape.height)});
    render::MeshRenderParams rp;
    rp.px_per_m = 260;
    render::render_meshes_png(views, a.png, rp);
    std::printf("\nlineup: %s\n", a.png.c_str());
  }
}

}  // namespace

void add_body_report(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand("body-report",
                                     "the body model against CDC growth and segment-mass tables");
  cmd->add_option("--data", a->data, "data folder (default $PSP_DATA_DIR or ../shared/data)");
  cmd->add_option("--ages", a->ages, "ages in years")->delimiter(',')->capture_default_str();
  cmd->add_option("--lineup", a->lineup, "ages drawn side by side (boys at CDC P50)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the table as JSON");
  cmd->add_option("--png", a->png, "draw the lineup at true scale");
  cmd->callback([a] { run_report(*a); });
}

}  // namespace psp::apps
