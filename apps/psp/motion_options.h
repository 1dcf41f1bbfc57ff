// Options shared by the subcommands that read a motion file.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "apps/psp/commands.h"
#include "retarget/motion_file.h"

namespace psp::apps {

struct MotionOptions {
  retarget::MotionLoadParams load;
  std::string unit = "auto";
  double height_cm = 0;  // > 0: the template scaled to this stature (paper Eq. 1)
  int skip = 0;          // frames dropped from the start (after retargeting, before resampling)
  bool tpose_first = false;
  std::optional<body::BodyShape> body;
};

/// Adds --fps, --source-fps, --unit, --asf, --map, --height, --rest-frame, --skip, --tpose-first.
void add_motion_options(CLI::App& cmd, MotionOptions& o);
/// Loads a motion with the options (resolving the body and the T-pose shortcut).
body::Motion load_with_options(const std::string& path, MotionOptions& o,
                               retarget::RetargetReport* rep);
/// Motion files of files, folders (BVH, AMC, AMASS) and shared-data .tar.xz archives (unpacked
/// into the cache once, docs/data.md), sorted.
std::vector<std::string> collect_motion_files(const std::vector<std::string>& inputs);
/// The report as JSON (frames, duration, fidelity per bone, floor).
nlohmann::json report_json(const retarget::RetargetReport& r, const body::Motion& m);

}  // namespace psp::apps
