#include "render/stick_render.h"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "body/kinematics.h"
#include "core/error.h"
#include "render/png.h"

namespace psp::render {

using namespace body;

namespace {

// side of a joint for colouring: +1 left, -1 right, 0 centre
int side_of(int j) {
  const int m = mirror_joint(j);
  if (m == j) return 0;
  return std::string(kJointNames[size_t(j)]).rfind("L_", 0) == 0 ? 1 : -1;
}

struct View {
  int hor;      // world axis drawn to the right
  double sign;  // +1 or -1 for that axis
};

void draw_panel(cairo_t* cr, const FkFrame& fk, const BodyShape& shape, double x0, double y0,
                double size, const View& v, const Vec3& centre, double metres,
                const std::string& label) {
  const double px_per_m = size * 0.85 / metres;
  auto X = [&](const Vec3& p) {
    return x0 + size / 2 + v.sign * (p[v.hor] - centre[v.hor]) * px_per_m;
  };
  auto Y = [&](const Vec3& p) { return y0 + size * 0.93 - p.y() * px_per_m; };
  // floor
  cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
  cairo_set_line_width(cr, 1.0);
  cairo_move_to(cr, x0 + 4, y0 + size * 0.93);
  cairo_line_to(cr, x0 + size - 4, y0 + size * 0.93);
  cairo_stroke(cr);
  // bones, right side first so the left is drawn on top
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_width(cr, std::max(2.0, size / 90));
  for (int pass : {-1, 0, 1}) {
    for (int j = 1; j < kNumJoints; ++j) {
      if (side_of(j) != pass) continue;
      if (pass > 0)
        cairo_set_source_rgb(cr, 0.15, 0.35, 0.85);
      else if (pass < 0)
        cairo_set_source_rgb(cr, 0.85, 0.25, 0.2);
      else
        cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
      const Vec3& a = fk.p_wj[size_t(kParents[size_t(j)])];
      const Vec3& b = fk.p_wj[size_t(j)];
      cairo_move_to(cr, X(a), Y(a));
      cairo_line_to(cr, X(b), Y(b));
      cairo_stroke(cr);
    }
  }
  // head: a circle above the Head joint
  const Vec3 top = fk.p_wj[kHead] + fk.R_wj[kHead] * Vec3(0, shape.head_top * 0.55, 0);
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
  cairo_arc(cr, X(top), Y(top), shape.head_top * 0.5 * px_per_m, 0, 2 * M_PI);
  cairo_stroke(cr);
  // label
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_font_size(cr, std::max(10.0, size / 20));
  cairo_move_to(cr, x0 + 6, y0 + std::max(12.0, size / 16));
  cairo_show_text(cr, label.c_str());
}

}  // namespace

void render_stick_png(const Motion& m, const std::string& path, const StickRenderParams& p) {
  if (m.n_frames() == 0) throw Error(path + ": nothing to render, the motion has no frames");
  const int k = std::max(1, std::min(p.n_frames, m.n_frames()));
  const int rows = p.side_view ? 2 : 1;
  const int title_px = p.title.empty() ? 0 : 28;
  const int W = k * p.panel_px, H = rows * p.panel_px + title_px;
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surf(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H), cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surf.get()), cairo_destroy);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  if (!p.title.empty()) {
    cairo_set_source_rgb(cr.get(), 0, 0, 0);
    cairo_set_font_size(cr.get(), 16);
    cairo_move_to(cr.get(), 8, 20);
    cairo_show_text(cr.get(), p.title.c_str());
  }
  // one scale for all panels: the body height plus margin
  const double metres = std::max(1.0, m.shape.height * 1.25);
  FkFrame fk;
  for (int i = 0; i < k; ++i) {
    const int f = k == 1 ? 0 : int(std::lround(double(i) * (m.n_frames() - 1) / (k - 1)));
    forward_kinematics(m.shape, m.frame(f), m.root_w[size_t(f)], fk);
    const Vec3 c = fk.p_wj[0];
    const std::string label = fmt::format("t={:.2f}s", f / m.fps);
    // front: the subject faces the viewer, so its left (+x) is on the picture's right
    draw_panel(cr.get(), fk, m.shape, i * p.panel_px, title_px, p.panel_px, {0, 1.0}, c, metres,
               label);
    // side: seen from the subject's right, so forward (+z) is to the picture's right
    if (p.side_view)
      draw_panel(cr.get(), fk, m.shape, i * p.panel_px, title_px + p.panel_px, p.panel_px, {2, 1.0},
                 c, metres, "side");
  }
  write_png(surf.get(), path);
}

}  // namespace psp::render
