#include "view/view_results.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "body/kinematics.h"
#include "body/mpfb2.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "eval/pose_metrics.h"
#include "eval/track_eval.h"
#include "io/data_dir.h"
#include "io/gltf.h"
#include "io/npz.h"
#include "io/smpl_npz.h"
#include "pipeline/tracker.h"
#include "retarget/motion_file.h"

namespace psp::view {

namespace fs = std::filesystem;

namespace {

struct Loaded {
  body::Motion motion;
  body::BodySpec spec;
  std::vector<std::array<double, 2>> contact;
  std::vector<std::array<Vec3, 2>> grf;
};

std::string file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

namespace {

// the wearer and extras that PSP's npz carry (psp track / live / demo)
void npz_extras(const std::string& path, Loaded& l, const ViewOptions& o) {
  std::map<std::string, io::NpyArray> a;
  for (auto& x : io::read_npz(path)) a[x.name] = std::move(x);
  l.spec = body::choose_spec({"", o.height_m, o.age, o.sex}, io::smpl_npz_wearer(a, path), true);
  if (a.count("contact")) {
    const auto c = io::npy_doubles(a["contact"], path);
    for (size_t t = 0; t + 1 < c.size(); t += 2) l.contact.push_back({c[t], c[t + 1]});
  }
  if (a.count("grf")) {
    const auto g = io::npy_doubles(a["grf"], path);
    for (size_t t = 0; t + 5 < g.size(); t += 6)
      l.grf.push_back({Vec3(g[t], g[t + 1], g[t + 2]), Vec3(g[t + 3], g[t + 4], g[t + 5])});
  }
}

// the digest 4.1 joint error of each frame, as psp eval's tables compute it (cm)
std::vector<double> joint_error(const body::Motion& a, const body::Motion& g) {
  std::vector<double> e;
  std::vector<eval::Pose> pa(1), pg(1);
  for (int t = 0; t < std::min(a.n_frames(), g.n_frames()); ++t) {
    std::copy(a.frame(t), a.frame(t) + body::kNumJoints, pa[0].begin());
    std::copy(g.frame(t), g.frame(t) + body::kNumJoints, pg[0].begin());
    e.push_back(eval::pose_errors(g.shape, pa, pg, g.fps).joint_cm);
  }
  return e;
}

}  // namespace

std::shared_ptr<const body::Mpfb2Assets> optional_mpfb2(const std::string& data_dir) {
  try {
    const std::string dir = io::resolve_data_dir(data_dir);
    if (fs::exists(dir + "/body/mpfb2")) return body::Mpfb2Assets::load(dir + "/body/mpfb2");
  } catch (const Error&) {  // no data folder: bone boxes
  }
  return nullptr;
}

ShownBody shown_body(const body::BodySpec& spec, const body::Mpfb2Assets* assets) {
  ShownBody b;
  const body::UserBody tb = body::make_body(spec);
  b.describe = tb.describe;
  if (assets) {
    body::BodyModel bm = body::mesh_body(*assets, spec);
    b.shape = bm.shape;
    b.mesh = io::skinned_mesh(bm.mesh);
    b.mpfb2 = true;
  } else {
    b.shape = tb.shape;
    b.mesh = io::bone_boxes(b.shape);
  }
  return b;
}

std::vector<ViewResult> prepare_view(const std::vector<std::string>& files, const ViewOptions& o) {
  const auto assets = o.mesh ? optional_mpfb2(o.data_dir) : nullptr;
  std::vector<ViewResult> out;
  std::vector<body::Motion> motions;
  int gt_index = -1;
  for (const std::string& f : files) {
    ViewResult r;
    r.name = fs::path(f).stem().string();
    const std::string ext = to_lower(fs::path(f).extension().string());
    if (!fs::exists(f)) throw Error(f + ": no such file");
    if (ext == ".glb") {
      r.glb = file_bytes(f);
      r.meta = {{"name", r.name}, {"kind", "glb"}};
      out.push_back(std::move(r));
      motions.emplace_back();
      continue;
    }
    Loaded l;
    l.spec = body::choose_spec({"", o.height_m, o.age, o.sex}, std::nullopt, true);
    if (ext == ".npz") npz_extras(f, l, o);
    const ShownBody sb = shown_body(l.spec, assets.get());
    retarget::MotionLoadParams mp;
    mp.body = &sb.shape;
    l.motion = retarget::load_motion(f, mp);
    const bool is_gt = !o.gt.empty() && fs::equivalent(fs::path(f), fs::path(o.gt));
    if (is_gt) gt_index = int(out.size());
    io::GltfParams gp;
    gp.name = r.name;
    if (is_gt) gp.color = {0.55f, 0.6f, 0.65f, 1.0f};
    r.glb = io::glb_bytes(l.motion, sb.mesh, gp);
    nlohmann::json contact = nlohmann::json::array(), grf = nlohmann::json::array();
    for (const auto& c : l.contact) contact.push_back({c[0], c[1]});
    for (const auto& g : l.grf)
      grf.push_back({{g[0].x(), g[0].y(), g[0].z()}, {g[1].x(), g[1].y(), g[1].z()}});
    r.meta = {{"name", r.name},
              {"kind", ext.substr(1)},
              {"frames", l.motion.n_frames()},
              {"fps", l.motion.fps},
              {"height", l.motion.shape.height},
              {"mesh", sb.mpfb2 ? "mpfb2" : "bones"},
              {"contact", contact},
              {"grf", grf},
              {"is_gt", is_gt},
              {"body", sb.describe}};
    motions.push_back(l.motion);
    out.push_back(std::move(r));
  }
  if (!o.gt.empty() && gt_index < 0)
    throw Error("--gt " + o.gt + ": must be one of the files shown");
  for (size_t i = 0; gt_index >= 0 && i < out.size(); ++i)
    if (int(i) != gt_index && motions[i].n_frames() > 0)
      out[i].meta["error_cm"] = joint_error(motions[i], motions[size_t(gt_index)]);
  return out;
}

}  // namespace psp::view
