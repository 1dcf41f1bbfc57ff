#include "render/mesh_render.h"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <numeric>

#include "core/error.h"
#include "render/png.h"

namespace psp::render {

namespace {

// one view: picture x from world axis `hor` (sign), depth along `depth` (towards the viewer +)
struct View {
  int hor;
  double sign;
  int depth;
  double depth_sign;
};

void draw_mesh(cairo_t* cr, const MeshView& m, const View& v, double x_centre, double y_floor,
               double s) {
  const auto& F = *m.faces;
  std::vector<double> depth(F.size());
  for (size_t i = 0; i < F.size(); ++i) {
    double d = 0;
    for (int k = 0; k < 4; ++k) d += m.vertices[size_t(F[i][size_t(k)])][v.depth] * v.depth_sign;
    depth[i] = d;
  }
  std::vector<size_t> order(F.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return depth[a] < depth[b]; });  // far first
  Vec3 view_dir = Vec3::Zero();
  view_dir[v.depth] = v.depth_sign;
  const Vec3 light = (view_dir + Vec3(0.3, 0.6, 0)).normalized();
  for (size_t i : order) {
    const auto& f = F[i];
    const Vec3& a = m.vertices[size_t(f[0])];
    const Vec3& b = m.vertices[size_t(f[1])];
    const Vec3& c = m.vertices[size_t(f[2])];
    const Vec3& d = m.vertices[size_t(f[3])];
    Vec3 n = (c - a).cross(d - b);
    if (n.norm() < 1e-12) n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    const double shade = 0.25 + 0.75 * std::abs(n.dot(light));
    cairo_set_source_rgb(cr, 0.93 * shade, 0.78 * shade, 0.66 * shade);
    for (int k = 0; k < 4; ++k) {
      const Vec3& p = m.vertices[size_t(f[size_t(k)])];
      const double X = x_centre + v.sign * p[v.hor] * s, Y = y_floor - p.y() * s;
      if (k == 0)
        cairo_move_to(cr, X, Y);
      else
        cairo_line_to(cr, X, Y);
    }
    cairo_close_path(cr);
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, 0.3);
    cairo_stroke(cr);
  }
}

}  // namespace

void render_meshes_png(const std::vector<MeshView>& meshes, const std::string& path,
                       const MeshRenderParams& p) {
  if (meshes.empty()) throw Error(path + ": no meshes to render");
  struct Box {
    double xl = 1e9, xh = -1e9, zl = 1e9, zh = -1e9;
  };
  double hmax = 0, width = 0;
  std::vector<Box> boxes;  // each mesh's extent in x (front view) and z (side view)
  for (const auto& m : meshes) {
    if (!m.faces || m.vertices.empty()) throw Error(path + ": a mesh without faces or vertices");
    Box b;
    for (const Vec3& v : m.vertices) {
      hmax = std::max(hmax, v.y());
      b.xl = std::min(b.xl, v.x()), b.xh = std::max(b.xh, v.x());
      b.zl = std::min(b.zl, v.z()), b.zh = std::max(b.zh, v.z());
    }
    boxes.push_back(b);
    width += b.xh - b.xl + (p.side_view ? b.zh - b.zl + 0.15 : 0) + 0.2;
  }
  const double s = p.px_per_m;
  const int margin = 50;
  const int W = int(margin + s * width) + margin;
  const int H = int(s * hmax) + 2 * margin + 20;
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surf(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H), cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surf.get()), cairo_destroy);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  const double y_floor = H - margin;
  // height scale every 10 cm
  cairo_set_source_rgb(cr.get(), 0.85, 0.85, 0.85);
  cairo_set_line_width(cr.get(), 1);
  cairo_set_font_size(cr.get(), 11);
  for (int cm = 0; cm <= int(hmax * 100) + 10; cm += 10) {
    const double y = y_floor - cm / 100.0 * s;
    cairo_move_to(cr.get(), 30, y);
    cairo_line_to(cr.get(), W, y);
    cairo_stroke(cr.get());
    cairo_move_to(cr.get(), 2, y + 4);
    cairo_show_text(cr.get(), std::to_string(cm).c_str());
  }
  double x = margin;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const MeshView& m = meshes[i];
    const auto [xl, xh, zl, zh] = boxes[i];
    // front: the subject faces the viewer (+z), its left (+x) on the picture's right
    draw_mesh(cr.get(), m, {0, 1.0, 2, 1.0}, x + 0.1 * s - xl * s, y_floor, s);
    double label_x = x;
    x += (xh - xl + 0.1) * s;
    if (p.side_view) {  // from the subject's right: forward (+z) to the picture's right
      draw_mesh(cr.get(), m, {2, 1.0, 0, -1.0}, x + 0.05 * s - zl * s, y_floor, s);
      x += (zh - zl + 0.15) * s;
    }
    x += 0.1 * s;
    cairo_set_source_rgb(cr.get(), 0, 0, 0);
    cairo_set_font_size(cr.get(), 14);
    cairo_move_to(cr.get(), label_x + 0.1 * s, y_floor + 30);
    cairo_show_text(cr.get(), m.label.c_str());
  }
  write_png(surf.get(), path);
}

}  // namespace psp::render
