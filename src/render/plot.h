// Small line plots (cairo PNG): time series with axes, grid and a legend.
#pragma once

#include <string>
#include <vector>

namespace psp::render {

struct Series {
  std::string label;
  std::vector<double> x, y;
  double r = 0, g = 0, b = 0;  // colour
};

struct PlotParams {
  int width = 900, height = 380;
  std::string title, x_label, y_label;
};

/// One panel of line series (a non-finite point is a gap); throws psp::Error if the PNG cannot be
/// written or a series is empty.
void plot_png(const std::vector<Series>& series, const std::string& path,
              const PlotParams& params = {});

}  // namespace psp::render
