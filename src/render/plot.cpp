#include "render/plot.h"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.h"
#include "render/png.h"

namespace psp::render {

namespace {
double nice_step(double range) {
  const double raw = range / 6, p = std::pow(10, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) return m * p;
  return 10 * p;
}
}  // namespace

void plot_png(const std::vector<Series>& series, const std::string& path, const PlotParams& p) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Series& s : series) {
    if (s.x.empty() || s.x.size() != s.y.size())
      throw Error(path + ": series '" + s.label + "' is empty or ragged");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (series.empty()) throw Error(path + ": nothing to plot");
  if (y1 - y0 < 1e-9) {
    y0 -= 1;
    y1 += 1;
  }
  const double pad = 0.04 * (y1 - y0);  // a series at the extreme stays off the frame
  y0 -= pad, y1 += pad;
  if (x1 - x0 < 1e-9) x1 = x0 + 1;
  const double L = 70, R = 20, T = 36, B = 50, W = p.width - L - R, H = p.height - T - B;
  auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * W; };
  auto Y = [&](double y) { return T + (y1 - y) / (y1 - y0) * H; };
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surf(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, p.width, p.height), cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surf.get()), cairo_destroy);
  cairo_t* c = cr.get();
  cairo_set_source_rgb(c, 1, 1, 1);
  cairo_paint(c);
  cairo_set_font_size(c, 12);
  // grid and tick labels
  for (int axis = 0; axis < 2; ++axis) {
    const double lo = axis ? y0 : x0, hi = axis ? y1 : x1, step = nice_step(hi - lo);
    for (double v = std::ceil(lo / step) * step; v <= hi + 1e-12; v += step) {
      cairo_set_source_rgb(c, 0.88, 0.88, 0.88);
      cairo_set_line_width(c, 1);
      if (axis) {
        cairo_move_to(c, L, Y(v));
        cairo_line_to(c, L + W, Y(v));
      } else {
        cairo_move_to(c, X(v), T);
        cairo_line_to(c, X(v), T + H);
      }
      cairo_stroke(c);
      cairo_set_source_rgb(c, 0.2, 0.2, 0.2);
      const std::string s = fmt::format("{:g}", std::abs(v) < 1e-12 ? 0.0 : v);
      if (axis)
        cairo_move_to(c, 32, Y(v) + 4);
      else
        cairo_move_to(c, X(v) - 8, T + H + 16);
      cairo_show_text(c, s.c_str());
    }
  }
  cairo_set_source_rgb(c, 0, 0, 0);
  cairo_rectangle(c, L, T, W, H);
  cairo_stroke(c);
  cairo_move_to(c, L, 22);
  cairo_set_font_size(c, 15);
  cairo_show_text(c, p.title.c_str());
  cairo_set_font_size(c, 12);
  cairo_move_to(c, L + W / 2 - 30, p.height - 12);
  cairo_show_text(c, p.x_label.c_str());
  cairo_save(c);
  cairo_move_to(c, 16, T + H / 2 + 20);
  cairo_rotate(c, -M_PI / 2);
  cairo_show_text(c, p.y_label.c_str());
  cairo_restore(c);
  // series and legend
  for (size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    cairo_set_source_rgb(c, s.r, s.g, s.b);
    cairo_set_line_width(c, 1.6);
    bool pen = false;  // a non-finite value is a gap
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen = false;
        continue;
      }
      if (!pen)
        cairo_move_to(c, X(s.x[i]), Y(s.y[i]));
      else
        cairo_line_to(c, X(s.x[i]), Y(s.y[i]));
      pen = true;
    }
    cairo_stroke(c);
    const double ly = T + 16 + 18 * double(k);
    cairo_move_to(c, L + W - 230, ly - 4);
    cairo_line_to(c, L + W - 200, ly - 4);
    cairo_stroke(c);
    cairo_set_source_rgb(c, 0, 0, 0);
    cairo_move_to(c, L + W - 194, ly);
    cairo_show_text(c, s.label.c_str());
  }
  write_png(surf.get(), path);
}

}  // namespace psp::render
