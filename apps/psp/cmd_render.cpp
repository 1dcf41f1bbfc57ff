// psp render IN out.png: key frames of a motion as a stick figure, front and side.
#include <filesystem>
#include <memory>

#include "apps/psp/motion_options.h"
#include "render/stick_render.h"

namespace psp::apps {

namespace {
struct RenderArgs {
  std::string in, out;
  render::StickRenderParams render;
  MotionOptions motion;
};
}  // namespace

void add_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd =
      app.add_subcommand("render", "render key frames of a motion to a PNG (stick figure)");
  cmd->add_option("IN", a->in, "input motion (.bvh or .amc)")->required()->check(CLI::ExistingFile);
  cmd->add_option("OUT", a->out, "output .png")->required();
  cmd->add_option("--frames", a->render.n_frames, "number of key frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 40));
  cmd->add_option("--panel", a->render.panel_px, "panel size in pixels")
      ->capture_default_str()
      ->check(CLI::Range(64, 2048));
  cmd->add_flag("!--no-side", a->render.side_view, "front view only");
  add_motion_options(*cmd, a->motion);
  cmd->callback([a] {
    retarget::RetargetReport rep;
    const body::Motion m = load_with_options(a->in, a->motion, &rep);
    if (a->render.title.empty())
      a->render.title = std::filesystem::path(a->in).filename().string() + "  (" + rep.family +
                        ", " + std::to_string(m.n_frames()) + " frames)";
    render::render_stick_png(m, a->out, a->render);
    std::printf("%s\n", a->out.c_str());
  });
}

}  // namespace psp::apps
