// BVH motion files: a reader for any skeleton (any channels per joint, in any order, End Sites,
// cm / m / mm / inches) and a writer for the 24-joint PSP skeleton.
#pragma once

#include <string>

#include "body/motion.h"
#include "core/text_reader.h"
#include "io/source_skeleton.h"

namespace psp::io {

enum class LengthUnit { kAuto, kMetre, kCentimetre, kMillimetre, kInch };
/// Parses "auto", "m", "cm", "mm", "in"; throws psp::Error otherwise.
LengthUnit parse_length_unit(const std::string& s);
/// Metres per unit (0 for kAuto).
double metres_per_unit(LengthUnit u);

struct BvhReadParams {
  LengthUnit unit = LengthUnit::kAuto;  // auto: from the skeleton's size (a human is 0.3-3 m)
  double fps_override = 0.0;            // > 0 replaces the file's Frame Time
  long max_frames = 10'000'000;         // refuse absurd frame counts (about 46 h at 60 Hz)
  /// Position channels of a joint either replace its OFFSET or add to it; auto decides per joint
  /// from the data (replace when the channel values look like the offset, e.g. Bandai; add when
  /// they are small next to it, e.g. iClone's root).
  enum class PositionChannels { kAuto, kReplace, kAdd } position_channels = PositionChannels::kAuto;
};

/// Reads a BVH file; throws psp::ParseError naming file, line and field on bad input.
SourceMotion read_bvh(const TextFile& file, const BvhReadParams& params = {});
SourceMotion read_bvh(const std::string& path, const BvhReadParams& params = {});

struct BvhWriteParams {
  LengthUnit unit = LengthUnit::kCentimetre;  // cm is what most tools expect
  std::string rotation_order = "ZXY";         // intrinsic, as BVH channels are listed
  int precision = 6;                          // significant digits
};

/// Writes a 24-joint motion as BVH. The ROOT is the pelvis (6 channels), every other joint has
/// 3 rotation channels; leaves get an End Site. Reading it back gives the same motion.
std::string write_bvh(const body::Motion& motion, const BvhWriteParams& params = {});
/// Writes to a file; the file is replaced only after the text is complete.
void write_bvh_file(const std::string& path, const body::Motion& motion,
                    const BvhWriteParams& params = {});

}  // namespace psp::io
