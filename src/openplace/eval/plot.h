#pragma once
// A small line plot rendered to an RGB image, for the benchmark pictures
// (coverage and RmIoU versus alpha). Axes span [0, 1] x [0, 1]. Written here
// because no Debian C++ plotting library is light enough to be worth it.
#include <string>
#include <vector>

#include "openplace/io/png.h"

namespace openplace {

struct PlotSeries {
  std::string name;  // shown in the legend (A-Z, 0-9, space and -.*=()/ are drawn; others as blanks)
  Rgb8 color;
  bool dashed = false;
  std::vector<std::pair<double, double>> points;  // (x, y) in [0, 1]
};

struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  int width = 720, height = 480;
};

Image8 RenderLinePlot(const PlotSpec& spec);
// Draws text with a 5x7 pixel font (scale = pixel size), upper-cased.
void DrawText(Image8& image, int x, int y, const std::string& text, Rgb8 color, int scale = 1);

}  // namespace openplace
