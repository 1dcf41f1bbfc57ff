// psp convert IN OUT.bvh: any motion file onto the 24-joint skeleton at 60 Hz, with a fidelity
// report.
#include <fmt/format.h>

#include <fstream>
#include <memory>

#include "apps/psp/motion_options.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "io/bvh.h"
#include "io/output_path.h"

namespace psp::apps {

namespace {
struct ConvertArgs {
  std::string in, out, report;
  std::string out_unit = "cm";
  MotionOptions motion;
};

void run_convert(ConvertArgs& a) {
  io::check_output(a.out, {a.in, a.motion.load.asf, a.motion.load.joint_map}, "OUT", {".bvh"});
  if (!a.report.empty())
    io::check_output(a.report, {a.in, a.out, a.motion.load.asf, a.motion.load.joint_map},
                     "--report", {".json"});
  retarget::RetargetReport rep;
  const body::Motion m = load_with_options(a.in, a.motion, &rep);
  io::BvhWriteParams wp;
  wp.unit = io::parse_length_unit(a.out_unit);
  if (wp.unit == io::LengthUnit::kAuto) throw Error("--out-unit must be m, cm, mm or in");
  io::write_bvh_file(a.out, m, wp);
  const nlohmann::json j = report_json(rep, m);
  std::printf("%s -> %s\n", a.in.c_str(), a.out.c_str());
  std::printf("  skeleton family   %s\n", rep.family.c_str());
  std::printf("  frames            %d at %.4g fps (source %d at %.4g fps), %.2f s\n", m.n_frames(),
              m.fps, rep.n_frames, rep.source_fps, m.duration());
  std::printf("  body              %s, %.3f m\n", m.shape.name.c_str(), m.shape.height);
  std::printf(
      "  bone direction    mean %.3f deg, max %.3f deg (raw, with rest-shape differences: mean "
      "%.2f, max %.2f)\n",
      rep.mean_bone_error_deg, rep.max_bone_error_deg, rep.raw_mean_bone_error_deg,
      rep.raw_max_bone_error_deg);
  std::printf(
      "  lowest foot point %.4f m at source frame %d (frames below -1 cm: %.1f%%), floor moved "
      "%.3f m\n",
      rep.lowest_foot_m, rep.lowest_foot_frame, 100 * rep.frames_below_1cm, rep.floor_offset);
  if (!a.report.empty()) {
    write_text_file(a.report, j.dump(2) + "\n");
  }
}
}  // namespace

void add_convert(CLI::App& app) {
  auto a = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand(
      "convert", "convert a motion file (BVH, ASF/AMC) to a 24-joint BVH at 60 Hz");
  cmd->add_option("IN", a->in, "input motion (.bvh or .amc)")->required()->check(CLI::ExistingFile);
  cmd->add_option("OUT", a->out, "output .bvh")->required();
  cmd->add_option("--report", a->report, "write the conversion report (JSON)");
  cmd->add_option("--out-unit", a->out_unit, "length unit of the output BVH: m, cm, mm, in")
      ->capture_default_str();
  add_motion_options(*cmd, a->motion);
  cmd->callback([a] { run_convert(*a); });
}

}  // namespace psp::apps
