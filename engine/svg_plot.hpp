#pragma once
// Plots as inline SVG for the HTML report: axes with ticks at round numbers, labelled
// with their units; scatter, line and polygon series; a legend. No scripts, no fonts
// beyond the browser's own sans-serif: the report works offline.
#include <string>
#include <utility>
#include <vector>

namespace rehabopt {

struct SeriesStyle {
  enum class Marker { kNone, kDot, kCircle, kCross, kDiamond, kStar };
  Marker marker = Marker::kDot;
  std::string colour = "#1f77b4";
  double size = 2.5;       // marker radius in px
  double line_width = 0;   // > 0: the points are joined by a line
  bool closed = false;     // line: back to the first point (a boundary)
  double opacity = 1.0;
  double fill_opacity = 0;  // closed line: > 0 fills the polygon (a required region)
};

class SvgPlot {
 public:
  SvgPlot(std::string title, std::string x_label, std::string y_label, int width = 560, int height = 380);

  // NaN coordinates are left out; a NaN between line points breaks the line.
  void Add(std::string legend, std::vector<std::pair<double, double>> points, SeriesStyle style);
  // Markers coloured by a value each, on one colour scale for the plot (drawn as a bar
  // under the legend with `label`); NaN values are drawn grey.
  void AddColoured(std::string legend, std::vector<std::pair<double, double>> points, std::vector<double> values,
                   SeriesStyle style, const std::string& label);
  // Markers with vertical error bars of +-errors[k] (a Monte-Carlo estimate and its standard error).
  void AddWithErrors(std::string legend, std::vector<std::pair<double, double>> points, std::vector<double> errors,
                     SeriesStyle style);
  // Equal scales on both axes (workspaces, design maps in one unit).
  void EqualAspect() { equal_aspect_ = true; }
  // Fixes an axis range (e.g. a design variable's bounds) instead of fitting the data.
  void XRange(double lo, double hi) { x_range_ = {lo, hi}, fixed_x_ = true; }
  void YRange(double lo, double hi) { y_range_ = {lo, hi}, fixed_y_ = true; }
  bool empty() const;

  std::string Render() const;

 private:
  struct Series {
    std::string legend;
    std::vector<std::pair<double, double>> points;
    SeriesStyle style;
    std::vector<double> values;  // per point: its colour on the plot's scale
    std::vector<double> errors;  // per point: half its error bar
  };
  std::string colour_label_;
  std::string title_, x_label_, y_label_;
  int width_, height_;
  std::vector<Series> series_;
  bool equal_aspect_ = false, fixed_x_ = false, fixed_y_ = false;
  std::pair<double, double> x_range_, y_range_;
};

// Escapes text for HTML and SVG.
std::string Escape(const std::string& text);

}  // namespace rehabopt
