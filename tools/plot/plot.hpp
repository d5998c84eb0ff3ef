#pragma once
// PNG plots through gnuplot (pngcairo): stacked line panels, heat maps over a grid, and filled
// polygons (partition slices). Data and script go to a temporary folder; the PNG is written
// atomically. Throws InputError naming the output file if gnuplot is missing or fails.
#include <filesystem>
#include <string>
#include <vector>

namespace empc::plot {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string style = "lines";  // gnuplot style: "lines", "points", "linespoints", "steps"
};

struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
};

// Panels stacked vertically, sharing the figure's width.
void lines(const std::filesystem::path& png, const std::string& title,
           const std::vector<Panel>& panels, int width = 1100, int panel_height = 280);

// z is row-major over (y, x): z[iy * x.size() + ix]. NaN entries are left blank.
struct Heatmap {
  std::string title, xlabel, ylabel, zlabel;
  std::vector<double> x, y, z;
};
void heatmap(const std::filesystem::path& png, const Heatmap& map, int width = 800,
             int height = 600);
// Several heat maps side by side in one PNG (columns x rows layout computed from the count).
void heatmaps(const std::filesystem::path& png, const std::string& title,
              const std::vector<Heatmap>& maps, int tile_width = 560, int tile_height = 420);

struct Polygon {
  std::vector<double> x, y;  // vertices in order
  double value = 0;          // colour (e.g. region index or law index)
};
void polygons(const std::filesystem::path& png, const std::string& title, const std::string& xlabel,
              const std::string& ylabel, const std::vector<Polygon>& polys, int width = 900,
              int height = 800);

}  // namespace empc::plot
