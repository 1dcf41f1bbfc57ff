// psp body-tables: generates the embedded body tables (template body, IMU sites, shape space)
// from MPFB2 and CDC, writes src/body/generated/body_tables_data.cpp, and checks the shape space
// against full MPFB2 bodies.
//   ./build/bin/psp body-tables --out src/body/generated/body_tables_data.cpp
#include <fmt/format.h>

#include <fstream>
#include <memory>
#include <random>

#include "apps/psp/commands.h"
#include "body/body_tables.h"
#include "body/growth.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "io/data_dir.h"

namespace psp::apps {

namespace {

struct TablesArgs {
  std::string data, out;
  int check = 40;
};

// knots: half-yearly while children grow fastest, yearly to 20, then sparser
std::vector<double> age_knots() {
  std::vector<double> a = {1,  1.5, 2,  2.5, 3,  3.5, 4,    5,  6,  7,  8,  9,  10, 11, 12, 13, 14,
                           15, 16,  17, 18,  19, 20,  22.5, 25, 30, 35, 40, 50, 60, 70, 80, 90};
  return a;
}

double cdc_height(const body::GrowthTables& cdc, char sex, double age, double pct) {
  return cdc.stature_cm(sex, std::min(age, 20.0), pct) / 100.0;
}

body::ShapeSample sample(const body::Mpfb2Assets& a, double age, char sex, double height_m,
                         const std::array<int, kImus>& imu_vertices,
                         body::MassProperties* mp_out = nullptr,
                         body::BodyModel* model_out = nullptr) {
  body::BodyParams p;
  p.age_years = age;
  p.sex = sex;
  p.height_cm = 100 * height_m;
  body::BodyModel m = body::build_body(a, p);
  const body::MassProperties mp = body::mass_properties(m.mesh, m.shape);
  body::ShapeSample s;
  s.shape = m.shape;
  for (int j = 0; j < body::kNumJoints; ++j)
    s.segment_mass[size_t(j)] = mp.segments[size_t(j)].mass;
  s.mass = mp.mass;
  if (imu_vertices[0] >= 0) {
    const auto sites = body::imu_sites(m, imu_vertices);
    for (int k = 0; k < kImus; ++k) s.imu_offsets[size_t(k)] = sites[size_t(k)].offset_j;
  }
  if (mp_out) *mp_out = mp;
  if (model_out) *model_out = std::move(m);
  return s;
}

std::string array_text(const std::string& decl, const std::vector<double>& v) {
  std::string s = decl + " = {";
  for (size_t i = 0; i < v.size(); ++i)
    s += (i % 6 ? " " : "\n    ") + fmt::format("{:.9g},", v[i]);
  return s + "\n};\n";
}

// the compiled shape space against full MPFB2 bodies at random ages and stature percentiles
void run_check(const TablesArgs& a) {
  const std::string data = io::resolve_data_dir(a.data);
  const auto assets = body::Mpfb2Assets::load(data + "/body/mpfb2");
  const auto cdc = body::GrowthTables::load(data + "/anthropometry/cdc-growth-2000");
  const body::BodyTables& t = body::embedded_tables();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> age(2, 60), pct(5, 95);
  double worst = 0, sum = 0, worst_mass = 0, worst_imu = 0;
  long n = 0;
  std::string worst_case;
  Progress bar("check", a.check);
  for (int i = 0; i < a.check; ++i) {
    const char sex = i % 2 ? 'f' : 'm';
    const double ag = age(rng), h = cdc_height(cdc, sex, ag, pct(rng));
    const body::ShapeSample full = sample(*assets, ag, sex, h, t.imu_vertices);
    const body::ShapeSample fit = body::shape_space_body(t, ag, sex, h);
    const auto pf = full.shape.rest_positions(), pq = fit.shape.rest_positions();
    for (int j = 0; j < body::kNumJoints; ++j) {
      const double e = (pf[size_t(j)] - pq[size_t(j)]).norm();
      sum += e;
      ++n;
      if (e > worst) {
        worst = e;
        worst_case = fmt::format("{} {:.1f} y {:.1f} cm joint {}", sex, ag, 100 * h,
                                 body::kJointNames[size_t(j)]);
      }
    }
    worst_mass = std::max(worst_mass, std::abs(fit.mass / full.mass - 1));
    for (int k = 0; k < kImus; ++k)
      worst_imu =
          std::max(worst_imu, (fit.imu_offsets[size_t(k)] - full.imu_offsets[size_t(k)]).norm());
    bar.tick();
  }
  bar.done();
  std::printf(
      "shape space vs full MPFB2, %d bodies (ages 2-60, stature P5-P95): joint position error mean "
      "%.2f mm, "
      "max %.2f mm (%s); mass error max %.2f%%; IMU site offset error max %.2f mm\n",
      a.check, 1000 * sum / double(n), 1000 * worst, worst_case.c_str(), 100 * worst_mass,
      1000 * worst_imu);
}

void run_tables(const TablesArgs& a) {
  const std::string data = io::resolve_data_dir(a.data);
  const auto assets = body::Mpfb2Assets::load(data + "/body/mpfb2");
  const auto cdc = body::GrowthTables::load(data + "/anthropometry/cdc-growth-2000");
  const std::vector<double> ages = age_knots();
  Progress bar("body-tables", long(1 + 2 * ages.size()));

  // the template: male, 30 y, CDC P50 stature at 20 y
  body::MassProperties tmp;
  body::BodyModel tmodel;
  const std::array<int, kImus> none = {-1, -1, -1, -1, -1, -1};
  body::ShapeSample tmpl =
      sample(*assets, 30, 'm', cdc_height(cdc, 'm', 30, 50), none, &tmp, &tmodel);
  const auto imu_v = body::choose_imu_vertices(tmodel);
  for (int k = 0; k < kImus; ++k)
    tmpl.imu_offsets[size_t(k)] = body::imu_sites(tmodel, imu_v)[size_t(k)].offset_j;
  const auto sites = body::imu_sites(tmodel, imu_v);
  bar.tick();

  std::vector<double> h50[2], p50[2], per_m[2];
  for (int sx = 0; sx < 2; ++sx) {
    const char sex = sx == 0 ? 'm' : 'f';
    for (double age : ages) {
      const double h5 = cdc_height(cdc, sex, age, 5), h = cdc_height(cdc, sex, age, 50),
                   h95 = cdc_height(cdc, sex, age, 95);
      const auto mid = body::pack(sample(*assets, age, sex, h, imu_v));
      const auto lo = body::pack(sample(*assets, age, sex, h5, imu_v));
      const auto hi = body::pack(sample(*assets, age, sex, h95, imu_v));
      h50[sx].push_back(h);
      for (int k = 0; k < body::kPackedSize; ++k) {
        p50[sx].push_back(mid[size_t(k)]);
        per_m[sx].push_back((hi[size_t(k)] - lo[size_t(k)]) / (h95 - h5));
      }
      bar.tick(1, fmt::format("{} {:g} y", sex, age));
    }
  }
  bar.done();

  std::string out =
      "// Generated by `psp body-tables` from MPFB2 (CC0) and the CDC 2000 growth charts (public "
      "domain).\n"
      "// Do not edit: regenerate with\n//   ./build/bin/psp body-tables --out "
      "src/body/generated/body_tables_data.cpp\n"
      "#include \"body/generated/body_tables_data.h\"\n\nnamespace psp::body::generated {\n\n";
  out += fmt::format("const int kPacked = {};\n", body::kPackedSize);
  const auto tp = body::pack(tmpl);
  out += array_text(fmt::format("const double kTemplate[{}]", body::kPackedSize),
                    std::vector<double>(tp.begin(), tp.end()));
  std::vector<double> segs;
  for (const auto& s : tmp.segments) {
    segs.insert(segs.end(),
                {s.mass, s.com_j.x(), s.com_j.y(), s.com_j.z(), s.inertia(0, 0), s.inertia(1, 1),
                 s.inertia(2, 2), s.inertia(0, 1), s.inertia(0, 2), s.inertia(1, 2)});
  }
  out += array_text("const double kTemplateSegments[240]", segs);
  out += fmt::format("const int kImuVertices[6] = {{{}, {}, {}, {}, {}, {}}};\n", imu_v[0],
                     imu_v[1], imu_v[2], imu_v[3], imu_v[4], imu_v[5]);
  std::vector<double> offs;
  for (const auto& s : sites)
    offs.insert(offs.end(), {s.offset_j.x(), s.offset_j.y(), s.offset_j.z()});
  out += array_text("const double kImuOffsets[18]", offs);
  out += fmt::format("const int kNumAges = {};\n", ages.size());
  out += array_text(fmt::format("const double kAges[{}]", ages.size()), ages);
  std::vector<double> hh = h50[0];
  hh.insert(hh.end(), h50[1].begin(), h50[1].end());
  out += array_text(fmt::format("const double kP50Height[{}]", hh.size()), hh);
  std::vector<double> all50 = p50[0], allpm = per_m[0];
  all50.insert(all50.end(), p50[1].begin(), p50[1].end());
  allpm.insert(allpm.end(), per_m[1].begin(), per_m[1].end());
  out += array_text(fmt::format("const double kAtP50[{}]", all50.size()), all50);
  out += array_text(fmt::format("const double kPerMetre[{}]", allpm.size()), allpm);
  out += "\n}  // namespace psp::body::generated\n";
  write_text_file(a.out, out);
  std::printf("wrote %s (%zu bytes): template %.3f m %.1f kg, %zu age knots x 2 sexes\n",
              a.out.c_str(), out.size(), tmpl.shape.height, tmpl.mass, ages.size());
  std::printf("IMU vertices:");
  for (int k = 0; k < kImus; ++k) std::printf(" %s %d", kImuNames[size_t(k)], imu_v[size_t(k)]);
  std::printf("\n");
}

}  // namespace

void add_body_tables(CLI::App& app) {
  auto a = std::make_shared<TablesArgs>();
  CLI::App* cmd = app.add_subcommand(
      "body-tables",
      "generate the embedded body tables from MPFB2 (template, IMU sites, shape space)");
  cmd->add_option("--data", a->data, "data folder (default $PSP_DATA_DIR or ../shared/data)");
  cmd->add_option("--out", a->out,
                  "write the tables to this C++ file (src/body/generated/body_tables_data.cpp)");
  cmd->add_option("--check", a->check,
                  "compare the compiled shape space with this many full MPFB2 bodies")
      ->capture_default_str();
  cmd->callback([a] {
    if (!a->out.empty())
      run_tables(*a);
    else
      run_check(*a);
  });
}

}  // namespace psp::apps
