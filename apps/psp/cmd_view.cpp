// psp view [FILES...] [--gt FILE] [--port P] [--live PORT]: the browser viewer (docs/viewer.md) on
// localhost; psp export IN --gltf OUT.glb: the animated skinned body as glTF 2.0.
#include <csignal>
#include <filesystem>
#include <memory>
#include <thread>

#include "apps/psp/commands.h"
#include "apps/psp/motion_options.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "io/gltf.h"
#include "io/output_path.h"
#include "io/smpl_npz.h"
#include "pipeline/tracker.h"
#include "view/http_server.h"
#include "view/view_results.h"

#ifndef PSP_VIEWER_DIR
#define PSP_VIEWER_DIR ""
#endif

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_view_signal(int) { g_stop = true; }

struct ViewArgs {
  std::vector<std::string> files;
  std::string gt, static_dir, data, sex = "m";
  int port = 8080, live = 0;
  double height_cm = 0, age = -1, exit_after = 0;
  bool no_mesh = false;
};

void run_view(const ViewArgs& a) {
  const std::string dir = a.static_dir.empty() ? PSP_VIEWER_DIR : a.static_dir;
  if (!fs::exists(dir + "/index.html"))
    throw Error("viewer files not found in '" + dir +
                "' (build them: ./scripts/build.sh; or --static DIR)");
  view::ViewOptions o;
  o.height_m = a.height_cm / 100, o.age = a.age, o.sex = a.sex[0], o.gt = a.gt, o.data_dir = a.data,
  o.mesh = !a.no_mesh;
  std::fprintf(stderr, "psp view: preparing %zu file(s)...\n", a.files.size());
  const std::vector<view::ViewResult> results = view::prepare_view(a.files, o);
  nlohmann::json list = nlohmann::json::array();
  for (size_t i = 0; i < results.size(); ++i) {
    nlohmann::json m = results[i].meta;
    m["id"] = i;
    m["url"] = "/api/result/" + std::to_string(i) + ".glb";
    list.push_back(m);
  }
  const nlohmann::json config = {
      {"live",
       a.live > 0 ? nlohmann::json("ws://127.0.0.1:" + std::to_string(a.live)) : nlohmann::json()}};
  view::HttpServer server(a.port);
  std::signal(SIGINT, on_view_signal);
  std::signal(SIGTERM, on_view_signal);
  std::printf("psp view: open http://127.0.0.1:%d/ (%zu result(s)%s); Ctrl-C stops\n",
              server.port(), results.size(),
              a.live > 0 ? (", live from ws://127.0.0.1:" + std::to_string(a.live)).c_str() : "");
  std::fflush(stdout);
  const std::string list_s = list.dump(), config_s = config.dump();
  if (a.exit_after > 0)
    std::thread([t = a.exit_after] {
      std::this_thread::sleep_for(std::chrono::duration<double>(t));
      g_stop = true;
    }).detach();
  server.serve(
      dir,
      [&](const std::string& path) -> view::HttpResponse {
        if (path == "/api/results") return {200, "application/json", list_s};
        if (path == "/api/config") return {200, "application/json", config_s};
        const std::string pre = "/api/result/";
        if (path.rfind(pre, 0) == 0) {
          const size_t i = size_t(std::atoi(path.c_str() + pre.size()));
          if (i < results.size()) return {200, "model/gltf-binary", results[i].glb};
          return {404, "text/plain", "no such result"};
        }
        return {0, "", ""};
      },
      g_stop);
}

struct ExportArgs {
  std::string in, gltf, data, sex = "m";
  double age = -1;
  bool no_mesh = false;
  MotionOptions motion;
};

void run_export(ExportArgs& a) {
  io::check_output(a.gltf, {a.in}, "--gltf", {".glb"});
  // without --height a PSP result is shown on its own wearer (the template made a 114 cm child's
  // thigh 0.428 m: the mesh tore and the feet sank 20 cm)
  const bool npz = to_lower(fs::path(a.in).extension().string()) == ".npz";
  const body::BodySpec spec =
      body::choose_spec({"", a.motion.height_cm / 100, a.age, a.sex[0]},
                        npz ? io::smpl_npz_wearer(a.in) : std::nullopt, true);
  const auto assets = a.no_mesh ? nullptr : view::optional_mpfb2(a.data);
  const view::ShownBody sb = view::shown_body(spec, assets.get());
  a.motion.height_cm = 0;  // the body is set: not the template scaled
  a.motion.body = sb.shape;
  const body::Motion m = load_with_options(a.in, a.motion, nullptr);
  io::GltfParams gp;
  gp.name = fs::path(a.in).stem().string();
  io::write_glb(a.gltf, m, sb.mesh, gp);
  const std::string what = sb.mpfb2
                               ? "MPFB2 mesh, " + std::to_string(sb.mesh.rest.size()) + " vertices"
                               : "bone boxes (no MPFB2 data)";
  std::printf("wrote %s: %d frames at %.0f Hz on %s (%s)\n", a.gltf.c_str(), m.n_frames(), m.fps,
              sb.describe.c_str(), what.c_str());
}

}  // namespace

void add_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand("view", "the browser viewer on localhost (docs/viewer.md)");
  cmd->add_option("files", a->files, "results to show: PSP/SMPL/AMASS .npz, .bvh, .amc, .glb");
  cmd->add_option("--gt", a->gt,
                  "one of the files: the ground truth the others are scored against");
  cmd->add_option("--port", a->port, "HTTP port (0: any free one)")->capture_default_str();
  cmd->add_option("--live", a->live, "connect the page to psp live --ws PORT");
  cmd->add_option("--height", a->height_cm,
                  "stature in cm for files that do not name their wearer");
  cmd->add_option("--age", a->age, "age (with --height)");
  cmd->add_option("--sex", a->sex, "m or f")->check(CLI::IsMember({"m", "f"}));
  cmd->add_flag("--no-mesh", a->no_mesh, "bone boxes instead of the MPFB2 mesh");
  cmd->add_option("--data", a->data, "data folder (MPFB2 meshes)");
  cmd->add_option("--static", a->static_dir, "viewer files (default: the build's viewer/)");
  cmd->add_option("--exit-after", a->exit_after, "stop after this many seconds (tests)");
  cmd->callback([a] { run_view(*a); });

  auto e = std::make_shared<ExportArgs>();
  CLI::App* ex = app.add_subcommand(
      "export", "an animated skinned body as glTF 2.0 (.glb; Blender, three.js)");
  ex->add_option("in", e->in, "motion: .bvh, .amc, SMPL/AMASS .npz")->required();
  ex->add_option("--gltf", e->gltf, "output .glb")->required();
  ex->add_option("--age", e->age,
                 "age: the MPFB2 body of that age (else the template scaled to --height)");
  ex->add_option("--sex", e->sex, "m or f")->check(CLI::IsMember({"m", "f"}));
  ex->add_flag("--no-mesh", e->no_mesh, "bone boxes instead of the MPFB2 mesh");
  ex->add_option("--data", e->data, "data folder (MPFB2 meshes)");
  add_motion_options(*ex, e->motion);
  ex->callback([e] { run_export(*e); });
}

}  // namespace psp::apps
