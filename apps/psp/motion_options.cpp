#include "apps/psp/motion_options.h"

#include <algorithm>
#include <filesystem>

#include "body/skeleton.h"
#include "core/error.h"
#include "io/data_dir.h"
#include "io/smpl_npz.h"

namespace psp::apps {

namespace fs = std::filesystem;

void add_motion_options(CLI::App& cmd, MotionOptions& o) {
  cmd.add_option("--fps", o.load.fps, "output frame rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 2000.0));
  cmd.add_option("--source-fps", o.load.source_fps,
                 "override the file's frame rate (AMC default 120)")
      ->check(CLI::Range(1.0, 2000.0));
  cmd.add_option("--unit", o.unit, "BVH length unit: auto, m, cm, mm, in")->capture_default_str();
  cmd.add_option("--asf", o.load.asf, "ASF skeleton for an AMC file (default: found next to it)");
  cmd.add_option("--map", o.load.joint_map, "JSON joint map {\"Pelvis\": \"source name\", ...}");
  cmd.add_option("--height", o.height_cm, "target stature in cm: the template scaled (paper Eq. 1)")
      ->check(CLI::Range(40.0, 250.0));
  cmd.add_option("--rest-frame", o.load.retarget.rest_frame,
                 "use this frame as the source rest pose");
  cmd.add_option("--skip", o.skip, "drop this many frames from the start")
      ->check(CLI::NonNegativeNumber);
  cmd.add_flag("--tpose-first", o.tpose_first,
               "frame 0 is a T-pose: use it as rest and drop it (CMU iClone)");
  cmd.add_flag("!--no-floor-fit", o.load.retarget.fit_floor,
               "keep the source height instead of fitting the floor");
}

body::Motion load_with_options(const std::string& path, MotionOptions& o,
                               retarget::RetargetReport* rep) {
  o.load.unit = io::parse_length_unit(o.unit);
  if (o.height_cm > 0) o.body = body::scale_to_height(body::template_body(), o.height_cm / 100.0);
  if (o.body) o.load.body = &*o.body;  // a body chosen by the command (export, view): its bones
  o.load.skip_frames = o.skip;
  if (o.tpose_first) retarget::use_tpose_first_frame(o.load);
  return retarget::load_motion(path, o.load, rep);
}

nlohmann::json report_json(const retarget::RetargetReport& r, const body::Motion& m) {
  nlohmann::json j;
  j["family"] = r.family;
  j["source_frames"] = r.n_frames;
  j["source_fps"] = r.source_fps;
  j["frames"] = m.n_frames();
  j["fps"] = m.fps;
  j["duration_s"] = m.duration();
  j["body"] = {{"name", m.shape.name}, {"height_m", m.shape.height}};
  j["translation_scale"] = r.scale;
  j["floor_offset_m"] = r.floor_offset;
  j["lowest_foot_m"] = r.lowest_foot_m;
  j["frames_below_1cm"] = r.frames_below_1cm;
  j["bone_direction_error_deg"] = {{"mean", r.mean_bone_error_deg}, {"max", r.max_bone_error_deg}};
  j["bone_direction_error_raw_deg"] = {{"mean", r.raw_mean_bone_error_deg},
                                       {"max", r.raw_max_bone_error_deg}};
  j["lowest_foot_frame"] = r.lowest_foot_frame;
  nlohmann::json bones = nlohmann::json::object();
  for (int b = 1; b < body::kNumJoints; ++b)
    if (r.bone_mean_deg[size_t(b)] >= 0)
      bones[body::kJointNames[size_t(b)]] = {{"mean", r.bone_mean_deg[size_t(b)]},
                                             {"max", r.bone_max_deg[size_t(b)]}};
  j["per_bone_deg"] = bones;
  nlohmann::json tw = nlohmann::json::object();
  for (int b = 1; b < body::kNumJoints; ++b)
    if (r.twist_fix_deg[size_t(b)] != 0)
      tw[body::kJointNames[size_t(b)]] = r.twist_fix_deg[size_t(b)];
  j["twist_fix_deg"] = tw;
  return j;
}

std::vector<std::string> collect_motion_files(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const auto& given : inputs) {
    // a shared-data archive is unpacked into the cache once (docs/data.md)
    const bool archive = given.size() > 7 && given.compare(given.size() - 7, 7, ".tar.xz") == 0;
    const std::string in = archive && fs::exists(given) ? io::unpack_archive(given) : given;
    if (fs::is_directory(in)) {
      for (const auto& e : fs::recursive_directory_iterator(in)) {
        const std::string ext = e.path().extension().string();
        if (ext == ".bvh" || ext == ".amc" || io::is_amass_motion_name(e.path().string()))
          files.push_back(e.path().string());
      }
    } else if (fs::exists(in)) {
      files.push_back(in);
    } else {
      throw Error(in + ": no such file or folder");
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace psp::apps
