// The scaling study's picture: bench/results/scaling.csv, written by
// bench/scaling_study.sh, drawn as two log-log panels by our own code (render::Image, its
// PNG writer and stb_easy_font's text), so that it needs no plotting package:
//
//   left   points per second against the cloud's points (sweep "points"), one line per
//          backend, with the one-matrix floor and the float3-copy roofline (sweep "limit")
//          and the peers run on a .vdb file (sweep "peer") as single markers
//   right  points per second against the probes (sweep "probes"), one line per backend
//          and falloff: solid for cutoff (the probe grid), dashed for inverse
//
//   build/bench/bench_plot_scaling bench/results/scaling.csv bench/results/scaling.png
//
// Columns are found by their header names; a field may not hold a comma.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "render/annotation.hpp"
#include "render/image.hpp"

namespace {

using probedeform::render::draw_text;
using probedeform::render::Image;
using probedeform::render::Rgb;
using probedeform::render::text_width;

constexpr int kPanelWidth = 720, kPanelHeight = 520;             // the plot, its axes and labels; the legend below
constexpr int kLeft = 80, kRight = 40, kTop = 48, kBottom = 64;  // plot area margins, pixels
constexpr int kFooter = 28;                                      // the machine line under both panels
constexpr Rgb kWhite{255, 255, 255}, kBlack{0, 0, 0}, kGrid{225, 225, 225}, kAxisText{60, 60, 60};

struct Row {
  std::map<std::string, std::string> fields;
  const std::string& operator[](const std::string& key) const {
    static const std::string empty;
    const auto it = fields.find(key);
    return it == fields.end() ? empty : it->second;
  }
  double number(const std::string& key) const {
    const std::string& text = (*this)[key];
    return text.empty() ? NAN : std::stod(text);
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  std::string field;
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::vector<Row> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty");
  const std::vector<std::string> header = split(line);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> values = split(line);
    Row row;
    for (std::size_t i = 0; i < header.size() && i < values.size(); ++i) row.fields[header[i]] = values[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

// 10^e as a tick label: 1 10 100 1k 10k 100k 1M ... 1G ...
std::string decade_label(int e) {
  static const char* const kUnits[] = {"", "k", "M", "G", "T"};
  if (e < 0) return "1e" + std::to_string(e);
  const int unit = std::min(e / 3, 4);
  char text[32];
  std::snprintf(text, sizeof text, "%.0f%s", std::pow(10.0, e - 3 * unit), kUnits[unit]);
  return text;
}

void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgb colour) {
  for (int y = std::max(0, y0); y < std::min(image.height(), y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(image.width(), x1); ++x) image.at(x, y) = colour;
  }
}

void disc(Image& image, double cx, double cy, double radius, Rgb colour) {
  const int r = static_cast<int>(std::ceil(radius));
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int x = static_cast<int>(std::lround(cx)) + dx, y = static_cast<int>(std::lround(cy)) + dy;
      if (x < 0 || y < 0 || x >= image.width() || y >= image.height()) continue;
      if (dx * dx + dy * dy <= radius * radius + 0.25) image.at(x, y) = colour;
    }
  }
}

// A segment `width` pixels wide; dashed: 9 pixels drawn, 6 left out, from the start.
void line(Image& image, double x0, double y0, double x1, double y1, double width, Rgb colour, bool dashed = false) {
  const double length = std::hypot(x1 - x0, y1 - y0);
  const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * length)));
  for (int s = 0; s <= steps; ++s) {
    const double t = static_cast<double>(s) / steps;
    if (dashed && std::fmod(t * length, 15.0) > 9.0) continue;
    disc(image, x0 + t * (x1 - x0), y0 + t * (y1 - y0), 0.5 * width, colour);
  }
}

struct Series {
  std::string label;
  Rgb colour;
  bool dashed = false;
  bool markers_only = false;
  std::vector<std::pair<double, double>> points;  // (x, points per second), x ascending
};

Rgb backend_colour(const std::string& backend) {
  if (backend == "cpu") return {31, 119, 180};
  if (backend == "vulkan") return {255, 127, 14};
  if (backend == "simd") return {44, 160, 44};
  if (backend == "floor") return {90, 90, 90};
  if (backend == "roofline") return {170, 170, 170};
  if (backend == "device-floor") return {255, 187, 120};
  if (backend.rfind("vdb_ax", 0) == 0) return {214, 39, 40};
  if (backend.rfind("probedeform", 0) == 0) return {148, 103, 189};
  return {140, 86, 75};
}

// Decades [lo, hi] that hold every value of `values`.
std::pair<int, int> decades(const std::vector<double>& values) {
  double lo = 1e300, hi = 0.0;
  for (double v : values) {
    if (!(v > 0.0)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (hi == 0.0) return {0, 1};
  const int a = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
  int b = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
  if (b <= a) b = a + 1;
  return {a, b};
}

constexpr int kLegendRow = 20;  // pixels a legend row

// Legend columns under a panel: as many as the longest label allows.
int legend_columns(const std::vector<Series>& series) {
  int widest = 0;
  for (const Series& s : series) widest = std::max(widest, text_width(s.label, 2) + 56);
  return std::clamp((kPanelWidth - kLeft) / std::max(widest, 1), 1, 3);
}

int legend_height(const std::vector<Series>& series) {
  const int columns = legend_columns(series);
  return kLegendRow * ((static_cast<int>(series.size()) + columns - 1) / columns) + 8;
}

void draw_panel(Image& image, int origin_x, const std::string& title, const std::string& x_label,
                const std::vector<Series>& series) {
  std::vector<double> xs, ys;
  for (const Series& s : series) {
    for (const auto& [x, y] : s.points) {
      xs.push_back(x);
      ys.push_back(y);
    }
  }
  const auto [x_lo, x_hi] = decades(xs);
  const auto [y_lo, y_hi] = decades(ys);
  const int left = origin_x + kLeft, right = origin_x + kPanelWidth - kRight, top = kTop,
            bottom = kPanelHeight - kBottom;
  const auto px = [&](double x) { return left + (std::log10(x) - x_lo) / (x_hi - x_lo) * (right - left); };
  const auto py = [&](double y) { return bottom - (std::log10(y) - y_lo) / (y_hi - y_lo) * (bottom - top); };

  draw_text(image, origin_x + (kPanelWidth - text_width(title, 2)) / 2, 14, title, kBlack, 2);
  // Grid and ticks: a line per decade, short ticks at 2..9 times it.
  for (int e = x_lo; e <= x_hi; ++e) {
    const int x = static_cast<int>(std::lround(px(std::pow(10.0, e))));
    fill_rect(image, x, top, x + 1, bottom, kGrid);
    fill_rect(image, x, bottom, x + 1, bottom + 7, kBlack);
    const std::string label = decade_label(e);
    draw_text(image, x - text_width(label, 2) / 2, bottom + 12, label, kAxisText, 2);
    for (int m = 2; m <= 9 && e < x_hi; ++m) {
      const int xm = static_cast<int>(std::lround(px(m * std::pow(10.0, e))));
      fill_rect(image, xm, bottom, xm + 1, bottom + 4, kBlack);
    }
  }
  for (int e = y_lo; e <= y_hi; ++e) {
    const int y = static_cast<int>(std::lround(py(std::pow(10.0, e))));
    fill_rect(image, left, y, right, y + 1, kGrid);
    fill_rect(image, left - 7, y, left, y + 1, kBlack);
    const std::string label = decade_label(e);
    draw_text(image, left - 12 - text_width(label, 2), y - 6, label, kAxisText, 2);
    for (int m = 2; m <= 9 && e < y_hi; ++m) {
      const int ym = static_cast<int>(std::lround(py(m * std::pow(10.0, e))));
      fill_rect(image, left - 4, ym, left, ym + 1, kBlack);
    }
  }
  fill_rect(image, left, top, left + 1, bottom + 1, kBlack);
  fill_rect(image, left, bottom, right + 1, bottom + 1, kBlack);
  draw_text(image, left + (right - left - text_width(x_label, 2)) / 2, bottom + 36, x_label, kBlack, 2);
  draw_text(image, origin_x + 8, top - 18, "points/s", kBlack, 2);

  for (const Series& s : series) {
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const double x = px(s.points[i].first), y = py(s.points[i].second);
      if (!s.markers_only && i + 1 < s.points.size()) {
        line(image, x, y, px(s.points[i + 1].first), py(s.points[i + 1].second), 2.5, s.colour, s.dashed);
      }
      disc(image, x, y, s.markers_only ? 5.5 : 4.0, s.colour);
    }
  }

  // The legend, under the axis, in as many columns as fit.
  const int columns = legend_columns(series);
  const int column_width = (kPanelWidth - kLeft) / columns;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const int x = left + column_width * (static_cast<int>(i) % columns);
    const int y = kPanelHeight + kLegendRow / 2 + kLegendRow * (static_cast<int>(i) / columns);
    if (!series[i].markers_only) line(image, x, y, x + 30, y, 2.5, series[i].colour, series[i].dashed);
    disc(image, x + 15, y, series[i].markers_only ? 5.5 : 4.0, series[i].colour);
    draw_text(image, x + 38, y - 6, series[i].label, kBlack, 2);
  }
}

// Rows of one sweep grouped into series by `key`, x from `x_column`, in the order first seen.
std::vector<Series> group(const std::vector<Row>& rows, const std::string& sweep, const std::string& x_column,
                          bool by_weights) {
  std::vector<Series> out;
  for (const Row& row : rows) {
    if (row["sweep"] != sweep) continue;
    const double y = row.number("points_per_second");
    if (!(y > 0.0)) continue;
    const std::string backend = row["backend"];
    std::string label = backend;
    if (by_weights) label += " " + row["weights"];
    if (sweep == "peer") label += " (" + row["blend"] + ", .vdb file to file)";
    if (backend == "floor") label = "floor: one matrix (CPU)";
    if (backend == "device-floor") label = "floor: one matrix (Vulkan dispatch)";
    if (backend == "roofline") label = "roofline: float3 copy (CPU)";
    auto it = std::find_if(out.begin(), out.end(), [&](const Series& s) { return s.label == label; });
    if (it == out.end()) {
      Series s;
      s.label = label;
      s.colour = backend_colour(backend);
      s.dashed = (by_weights && row["weights"] == "inverse") || sweep == "limit";
      s.markers_only = sweep == "peer";
      out.push_back(s);
      it = out.end() - 1;
    }
    it->points.emplace_back(row.number(x_column), y);
  }
  for (Series& s : out) std::sort(s.points.begin(), s.points.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: bench_plot_scaling SCALING.csv OUT.png\n";
    return 2;
  }
  try {
    const std::vector<Row> rows = read_csv(argv[1]);
    if (rows.empty()) throw std::runtime_error(std::string(argv[1]) + ": no rows");
    std::vector<Series> by_points = group(rows, "points", "points", false);
    for (Series& s : group(rows, "limit", "points", false)) by_points.push_back(std::move(s));
    for (Series& s : group(rows, "peer", "points", false)) by_points.push_back(std::move(s));
    const std::vector<Series> by_probes = group(rows, "probes", "probes", true);

    std::string points_title = "against points", probes_title = "against probes";
    // Some probe-sweep rows took fewer points than the first (bench/scaling_study.sh's caps).
    bool capped = false;
    std::string sweep_points;
    for (const Row& row : rows) {
      if (row["sweep"] != "probes") continue;
      if (sweep_points.empty()) sweep_points = row["points"];
      capped = capped || row["points"] != sweep_points;
    }
    for (const Row& row : rows) {
      if (row["sweep"] == "points" && points_title == "against points") {
        points_title = row["probes"] + " probes, " + row["blend"] + ", " + row["weights"] + " weights";
      }
      if (row["sweep"] == "probes" && probes_title == "against probes") {
        probes_title = decade_label(static_cast<int>(std::lround(std::log10(row.number("points"))))) + " points, " +
                       row["blend"] + " blend" + (capped ? " (fewer points where N*M is capped)" : "");
      }
    }
    const int legends = std::max(legend_height(by_points), legend_height(by_probes));
    Image image(2 * kPanelWidth, kPanelHeight + legends + kFooter, kWhite);
    draw_panel(image, 0, points_title, "points", by_points);
    draw_panel(image, kPanelWidth, probes_title, "probes", by_probes);
    const std::string machine = rows.front()["machine"];
    draw_text(image, 12, kPanelHeight + legends + 6, machine, kAxisText, 2);
    probedeform::render::write_png(image, argv[2]);
  } catch (const std::exception& e) {
    std::cerr << "bench_plot_scaling: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
