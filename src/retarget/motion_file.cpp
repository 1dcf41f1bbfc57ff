#include "retarget/motion_file.h"

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/text_reader.h"
#include "io/asf_amc.h"
#include "io/smpl_npz.h"

namespace psp::retarget {

using namespace io;  // the source skeletons and file readers

namespace {

std::string extension(const std::string& path) {
  return to_lower(std::filesystem::path(path).extension().string());
}

// skip frames, resample
body::Motion finish(const std::string& path, const MotionLoadParams& params, body::Motion m) {
  if (params.skip_frames > 0) {
    if (params.skip_frames >= m.n_frames())
      throw Error(path + ": skipping " + std::to_string(params.skip_frames) +
                  " frames leaves none");
    m.R_local.erase(m.R_local.begin(),
                    m.R_local.begin() + long(params.skip_frames) * body::kNumJoints);
    m.root_w.erase(m.root_w.begin(), m.root_w.begin() + params.skip_frames);
  }
  body::ResampleParams rp;
  rp.fps = params.fps;
  return body::resample(m, rp);
}

// a PSP-skeleton BVH back to a motion without retargeting: rotations copied, shape from file
body::Motion direct_motion(const SourceMotion& src) {
  using namespace body;
  Motion m;
  m.fps = src.fps;
  m.resize(src.n_frames);
  BodyShape& s = m.shape;
  s.name = "from-file";
  std::array<int, kNumJoints> idx;  // PSP joint -> index in the file (depth-first order there)
  for (int j = 0; j < kNumJoints; ++j) idx[size_t(j)] = src.skeleton.find(kJointNames[size_t(j)]);
  for (int j = 1; j < kNumJoints; ++j)
    s.offsets[size_t(j)] = src.skeleton.offsets[size_t(idx[size_t(j)])];
  // the writer puts the root OFFSET at 0; the soles (toe End Sites) define the rest height
  s.offsets[0] = Vec3::Zero();
  for (int side = 0; side < 2; ++side)
    s.feet[size_t(side)].toe_j =
        src.skeleton.end_sites[size_t(idx[size_t(side == 0 ? kLFoot : kRFoot)])];
  const auto rel = s.rest_positions();
  s.offsets[0].y() =
      -0.5 * (rel[kLFoot].y() + s.feet[0].toe_j.y() + rel[kRFoot].y() + s.feet[1].toe_j.y());
  const auto rest = s.rest_positions();
  for (int side = 0; side < 2; ++side) {
    const int ankle = side == 0 ? kLAnkle : kRAnkle;
    // the heel is not stored in BVH: on the sole (y = 0), behind the ankle as in the template
    s.feet[size_t(side)].heel_j = Vec3(0, -rest[size_t(ankle)].y(), 0);
  }
  s.head_top = src.skeleton.end_sites[size_t(idx[kHead])].y();
  s.height = rest[kHead].y() + s.head_top;
  const double k = s.height / template_body().height;
  for (auto& f : s.feet) f.heel_j.z() = template_body().feet[0].heel_j.z() * k;
  for (int f = 0; f < src.n_frames; ++f) {
    for (int j = 0; j < kNumJoints; ++j) m.frame(f)[j] = src.rotations(f)[idx[size_t(j)]];
    m.root_w[size_t(f)] = src.translations(f)[idx[0]];
  }
  return m;
}

}  // namespace

bool is_psp_skeleton(const SourceSkeleton& s) {
  if (s.size() != body::kNumJoints) return false;
  for (int j = 0; j < body::kNumJoints; ++j) {
    const int sj = s.find(body::kJointNames[size_t(j)]);
    if (sj < 0) return false;
    const int sp = s.parents[size_t(sj)];
    const int want = body::kParents[size_t(j)];
    if ((want < 0) != (sp < 0)) return false;
    if (want >= 0 && s.names[size_t(sp)] != body::kJointNames[size_t(want)]) return false;
  }
  return true;
}

namespace {
// every number of a source motion finite and of a size a body can have
void check_magnitudes(const SourceMotion& m, const std::string& path) {
  for (int j = 0; j < m.skeleton.size(); ++j)
    if (!(m.skeleton.offsets[size_t(j)].cwiseAbs().maxCoeff() <= kMaxSourceMetres) ||
        !(m.skeleton.end_sites[size_t(j)].cwiseAbs().maxCoeff() <= kMaxSourceMetres))
      throw Error(path + ": " + m.skeleton.names[size_t(j)] +
                  ": offset not finite or beyond 10 km");
  for (size_t i = 0; i < m.t_local.size(); ++i) {
    const size_t j = i % size_t(m.skeleton.size());
    if (!(m.t_local[i].cwiseAbs().maxCoeff() <= kMaxSourceMetres) || !m.R_local[i].allFinite())
      throw Error(path + ": frame " + std::to_string(i / size_t(m.skeleton.size())) + ": " +
                  m.skeleton.names[j] + ": position or rotation not finite or beyond 10 km");
  }
}

SourceMotion read_source_unchecked(const std::string& path, const MotionLoadParams& params) {
  const std::string ext = extension(path);
  if (ext == ".bvh") {
    BvhReadParams bp;
    bp.unit = params.unit;
    bp.fps_override = params.source_fps;
    return read_bvh(path, bp);
  }
  if (ext == ".amc") {
    const std::string asf_path = params.asf.empty() ? find_asf_for(path) : params.asf;
    if (asf_path.empty())
      throw Error(path + ": no ASF skeleton found next to it or in ../asf; give one with --asf");
    const AsfSkeleton asf = read_asf(asf_path);
    AmcReadParams ap;
    if (params.source_fps > 0) ap.fps = params.source_fps;
    return read_amc(path, asf, ap);
  }
  throw Error(path + ": unknown motion format '" + ext + "' (expected .bvh or .amc)");
}
}  // namespace

SourceMotion read_source_motion(const std::string& path, const MotionLoadParams& params) {
  SourceMotion m = read_source_unchecked(path, params);
  check_magnitudes(m, path);
  return m;
}

std::string sibling_joint_map(const std::string& motion_path) {
  const std::filesystem::path p = std::filesystem::path(motion_path).parent_path() / "map.json";
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec) ? p.string() : std::string();
}

body::Motion load_motion(const std::string& path, const MotionLoadParams& params,
                         RetargetReport* report) {
  body::Motion m;
  if (extension(path) == ".npz") {  // SMPL / AMASS: already SMPL's convention
    SmplNpzParams sp;
    sp.body = params.body;
    SmplNpzInfo info;
    m = read_smpl_npz_motion(path, sp, &info);
    if (params.source_fps > 0) m.fps = params.source_fps;
    if (report) {
      *report = RetargetReport{};
      report->family = info.source_joints == 24   ? "smpl npz (direct)"
                       : info.source_joints == 52 ? "amass smpl+h (direct)"
                                                  : "amass smpl-x (direct)";
      report->n_frames = m.n_frames();
      report->source_fps = m.fps;
    }
    return finish(path, params, std::move(m));
  }
  const SourceMotion src = read_source_motion(path, params);
  if (src.n_frames == 0) throw Error(path + ": the motion has no frames");
  if (params.keep_psp_skeleton && !params.body && params.joint_map.empty() &&
      is_psp_skeleton(src.skeleton)) {
    m = direct_motion(src);
    if (report) {
      *report = RetargetReport{};
      report->family = "psp (direct)";
      report->n_frames = src.n_frames;
      report->source_fps = src.fps;
    }
  } else {
    const std::string map_file =
        params.joint_map.empty() ? sibling_joint_map(path) : params.joint_map;
    const JointMap map = map_file.empty() ? detect_joint_map(src.skeleton, path)
                                          : read_joint_map(map_file, src.skeleton);
    m = retarget_motion(src, map, params.body ? *params.body : body::template_body(),
                        params.retarget, report);
  }
  return finish(path, params, std::move(m));
}

}  // namespace psp::retarget
