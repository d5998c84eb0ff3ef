#include "tools/plot/plot.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"

namespace empc::plot {

namespace fs = std::filesystem;

namespace {

// A scratch folder removed on scope exit.
struct Scratch {
  fs::path dir;
  Scratch() {
    std::random_device rd;
    dir = fs::temp_directory_path() / ("empc-plot-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '_') {
      out += "\\\\_";  // pngcairo uses enhanced text: keep underscores literal
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// A file name for the script: quoted, but underscores stay (they are text only in labels).
std::string quote_path(const fs::path& path) {
  std::string out = "\"";
  for (char c : path.string()) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "NaN";
  std::ostringstream ss;
  ss.precision(12);
  ss << v;
  return ss.str();
}

// Runs the script; the PNG is rendered in the scratch folder, then moved into place atomically.
void render(const fs::path& png, const Scratch& s, const std::string& body, int width, int height) {
  const fs::path tmp_png = s.dir / "out.png";
  const fs::path script = s.dir / "plot.gp";
  {
    std::ofstream gp(script);
    gp << "set terminal pngcairo size " << width << "," << height << " enhanced font 'Sans,10'\n"
       << "set output " << quote_path(tmp_png) << "\n"
       << "set datafile missing 'NaN'\n"
       << body << "\nunset output\n";
  }
  const std::string cmd =
      "gnuplot " + quote_path(script) + " > " + quote_path(s.dir / "log") + " 2>&1";
  if (std::system(cmd.c_str()) != 0 || !fs::exists(tmp_png)) {
    std::ifstream log(s.dir / "log");
    std::stringstream ss;
    ss << log.rdbuf();
    throw InputError(png.string() +
                     ": gnuplot failed (is gnuplot-nox installed?): " + ss.str().substr(0, 400));
  }
  write_file_atomic(png, read_file(tmp_png));
}

}  // namespace

void lines(const fs::path& png, const std::string& title, const std::vector<Panel>& panels,
           int width, int panel_height) {
  Scratch s;
  std::ostringstream gp;
  const int n = static_cast<int>(panels.size());
  gp << "set multiplot layout " << n << ",1 title " << quote(title) << "\n"
     << "set grid\nset key outside right top\n";
  for (int p = 0; p < n; ++p) {
    const Panel& panel = panels[p];
    gp << "set title " << quote(panel.title) << "\nset xlabel " << quote(panel.xlabel)
       << "\nset ylabel " << quote(panel.ylabel) << "\n";
    std::string plot = "plot ";
    for (std::size_t k = 0; k < panel.series.size(); ++k) {
      const Series& ser = panel.series[k];
      const fs::path data = s.dir / ("p" + std::to_string(p) + "_" + std::to_string(k) + ".dat");
      std::ofstream out(data);
      for (std::size_t i = 0; i < ser.x.size() && i < ser.y.size(); ++i)
        out << num(ser.x[i]) << ' ' << num(ser.y[i]) << '\n';
      if (k) plot += ", ";
      plot +=
          quote_path(data) + " using 1:2 with " + ser.style + " lw 1.5 title " + quote(ser.label);
    }
    gp << (panel.series.empty() ? std::string("plot NaN notitle") : plot) << "\n";
  }
  gp << "unset multiplot\n";
  render(png, s, gp.str(), width, panel_height * std::max(1, n) + 40);
}

namespace {

std::string heatmap_commands(const Scratch& s, const Heatmap& map, int index) {
  const fs::path data = s.dir / ("h" + std::to_string(index) + ".dat");
  std::ofstream out(data);
  // Each node as a cell centred on it (plot with boxxyerror would need cell sizes; "image" wants
  // a regular grid, so use pm3d map with corner interpolation off).
  for (std::size_t iy = 0; iy < map.y.size(); ++iy) {
    for (std::size_t ix = 0; ix < map.x.size(); ++ix)
      out << num(map.x[ix]) << ' ' << num(map.y[iy]) << ' ' << num(map.z[iy * map.x.size() + ix])
          << '\n';
    out << '\n';
  }
  std::ostringstream gp;
  gp << "set title " << quote(map.title) << "\nset xlabel " << quote(map.xlabel) << "\nset ylabel "
     << quote(map.ylabel) << "\nset cblabel " << quote(map.zlabel) << "\n"
     << "set view map\nset pm3d map corners2color c1\nset palette rgbformulae 33,13,10\n"
     << "splot " << quote_path(data) << " using 1:2:3 with pm3d notitle, " << quote_path(data)
     << " using 1:2:3 with points pt 7 ps 0.4 lc rgb 'black' nogrid notitle\n";
  return gp.str();
}

}  // namespace

void heatmap(const fs::path& png, const Heatmap& map, int width, int height) {
  Scratch s;
  render(png, s, heatmap_commands(s, map, 0), width, height);
}

void heatmaps(const fs::path& png, const std::string& title, const std::vector<Heatmap>& maps,
              int tile_width, int tile_height) {
  Scratch s;
  const int n = static_cast<int>(maps.size());
  const int cols = n <= 1 ? 1 : (n <= 4 ? 2 : 3);
  const int rows = (n + cols - 1) / cols;
  std::ostringstream gp;
  gp << "set multiplot layout " << rows << "," << cols << " title " << quote(title) << "\n";
  for (int k = 0; k < n; ++k) gp << heatmap_commands(s, maps[k], k);
  gp << "unset multiplot\n";
  render(png, s, gp.str(), tile_width * cols, tile_height * rows + 40);
}

void polygons(const fs::path& png, const std::string& title, const std::string& xlabel,
              const std::string& ylabel, const std::vector<Polygon>& polys, int width, int height) {
  Scratch s;
  const fs::path data = s.dir / "poly.dat";
  {
    std::ofstream out(data);
    for (const Polygon& p : polys) {
      if (p.x.empty()) continue;
      for (std::size_t i = 0; i <= p.x.size(); ++i) {
        const std::size_t k = i % p.x.size();  // close the outline
        out << num(p.x[k]) << ' ' << num(p.y[k]) << ' ' << num(p.value) << '\n';
      }
      out << "\n\n";
    }
  }
  std::ostringstream gp;
  gp << "set title " << quote(title) << "\nset xlabel " << quote(xlabel) << "\nset ylabel "
     << quote(ylabel) << "\nset palette rgbformulae 33,13,10\nunset colorbox\n"
     << "set style fill solid 0.85 border lc rgb 'black'\n"
     << "plot " << quote_path(data) << " using 1:2:3 with filledcurves closed lc palette notitle\n";
  render(png, s, gp.str(), width, height);
}

}  // namespace empc::plot
