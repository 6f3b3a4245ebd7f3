#include "engine/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace rehabopt {
namespace {

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string TickLabel(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Ticks at 1, 2 or 5 times a power of ten, about `target` of them over [lo, hi].
// A range without width, or too narrow for its magnitude to step through, gets its ends.
std::vector<double> Ticks(double lo, double hi, int target) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && hi > lo)) return {lo};
  const double raw = (hi - lo) / target;
  if (!(std::abs(lo) + raw > std::abs(lo) && std::abs(hi) + raw > std::abs(hi))) return {lo, hi};
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> t;
  const double first = std::ceil(lo / step - 1e-9);
  for (int k = 0; k <= 4 * target; ++k) {  // about `target`; the bound is for round-off's sake
    const double v = (first + k) * step;
    if (v > hi + step * 1e-9) break;
    t.push_back(v);
  }
  return t;
}

std::pair<double, double> Padded(double lo, double hi) {
  if (!(hi > lo)) {
    const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    return {lo - d, hi + d};
  }
  const double pad = 0.04 * (hi - lo);
  return {lo - pad, hi + pad};
}

// Viridis at five stops, interpolated: dark blue (low) to yellow (high), readable in grey.
std::string ScaleColour(double t) {
  static const double stops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  if (!std::isfinite(t)) return "#aaaaaa";
  t = std::clamp(t, 0.0, 1.0) * 4;
  const int k = std::min(3, static_cast<int>(t));
  const double f = t - k;
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(stops[k][0] + f * (stops[k + 1][0] - stops[k][0])),
                static_cast<int>(stops[k][1] + f * (stops[k + 1][1] - stops[k][1])),
                static_cast<int>(stops[k][2] + f * (stops[k + 1][2] - stops[k][2])));
  return buf;
}

}  // namespace

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

SvgPlot::SvgPlot(std::string title, std::string x_label, std::string y_label, int width, int height)
    : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)), width_(width),
      height_(height) {}

void SvgPlot::Add(std::string legend, std::vector<std::pair<double, double>> points, SeriesStyle style) {
  series_.push_back({std::move(legend), std::move(points), std::move(style), {}, {}});
}

void SvgPlot::AddColoured(std::string legend, std::vector<std::pair<double, double>> points, std::vector<double> values,
                          SeriesStyle style, const std::string& label) {
  colour_label_ = label;
  series_.push_back({std::move(legend), std::move(points), std::move(style), std::move(values), {}});
}

void SvgPlot::AddWithErrors(std::string legend, std::vector<std::pair<double, double>> points, std::vector<double> errors,
                            SeriesStyle style) {
  series_.push_back({std::move(legend), std::move(points), std::move(style), {}, std::move(errors)});
}

bool SvgPlot::empty() const {
  for (const auto& s : series_) {
    for (const auto& [x, y] : s.points) {
      if (std::isfinite(x) && std::isfinite(y)) return false;
    }
  }
  return true;
}

std::string SvgPlot::Render() const {
  const double left = 70, right = 16, top = 30, bottom = 48;
  const double legend_h = 18.0 * static_cast<double>(std::count_if(series_.begin(), series_.end(), [](const Series& s) {
                            return !s.legend.empty();
                          }));
  double v0 = INFINITY, v1 = -INFINITY;  // the colour scale's range
  for (const auto& s : series_) {
    for (const double v : s.values) {
      if (std::isfinite(v)) v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
  }
  const bool colour_bar = std::isfinite(v0);
  const double bar_h = colour_bar ? 40 : 0;
  const double pw = width_ - left - right, ph = height_ - top - bottom;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& s : series_) {
    for (std::size_t k = 0; k < s.points.size(); ++k) {
      const auto [x, y] = s.points[k];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      const double e = k < s.errors.size() && std::isfinite(s.errors[k]) ? s.errors[k] : 0;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y - e), y1 = std::max(y1, y + e);
    }
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  // A fixed range must have width (a design variable may have lower == upper).
  // Plain variables, not structured bindings: the lambdas below capture them (Clang 14).
  const std::pair<double, double> x_span = fixed_x_ && x_range_.second > x_range_.first ? x_range_ : Padded(x0, x1);
  const std::pair<double, double> y_span = fixed_y_ && y_range_.second > y_range_.first ? y_range_ : Padded(y0, y1);
  double xl = x_span.first, xh = x_span.second, yl = y_span.first, yh = y_span.second;
  if (equal_aspect_) {
    // Widen the narrower range so that one unit is as long on both axes.
    const double sx = (xh - xl) / pw, sy = (yh - yl) / ph, s = std::max(sx, sy);
    const double cx = 0.5 * (xl + xh), cy = 0.5 * (yl + yh);
    xl = cx - 0.5 * s * pw, xh = cx + 0.5 * s * pw, yl = cy - 0.5 * s * ph, yh = cy + 0.5 * s * ph;
  }
  auto X = [&](double x) { return left + (x - xl) / (xh - xl) * pw; };
  auto Y = [&](double y) { return top + (yh - y) / (yh - yl) * ph; };

  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" << width_ << "\" height=\""
     << height_ + legend_h + bar_h << "\" viewBox=\"0 0 " << width_ << ' ' << height_ + legend_h + bar_h
     << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  os << "<text x=\"" << width_ / 2 << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">"
     << Escape(title_) << "</text>\n";
  os << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
     << "\" fill=\"#fff\" stroke=\"#444\"/>\n";
  const auto xt = Ticks(xl, xh, 6), yt = Ticks(yl, yh, 6);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double t : xt) {
    os << "<line x1=\"" << Fmt(X(t)) << "\" y1=\"" << top << "\" x2=\"" << Fmt(X(t)) << "\" y2=\"" << top + ph
       << "\" stroke=\"#e4e4e4\"/><text x=\"" << Fmt(X(t)) << "\" y=\"" << top + ph + 15
       << "\" text-anchor=\"middle\">" << TickLabel(t, xs) << "</text>\n";
  }
  for (double t : yt) {
    os << "<line x1=\"" << left << "\" y1=\"" << Fmt(Y(t)) << "\" x2=\"" << left + pw << "\" y2=\"" << Fmt(Y(t))
       << "\" stroke=\"#e4e4e4\"/><text x=\"" << left - 5 << "\" y=\"" << Fmt(Y(t) + 4)
       << "\" text-anchor=\"end\">" << TickLabel(t, ys) << "</text>\n";
  }
  os << "<text x=\"" << left + pw / 2 << "\" y=\"" << top + ph + 36 << "\" text-anchor=\"middle\">"
     << Escape(x_label_) << "</text>\n";
  os << "<text transform=\"translate(16," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
     << Escape(y_label_) << "</text>\n";
  os << "<svg x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph << "\" viewBox=\""
     << left << ' ' << top << ' ' << pw << ' ' << ph << "\" overflow=\"hidden\">\n";

  auto marker = [&](const SeriesStyle& st, double px, double py) {
    const double r = st.size;
    switch (st.marker) {
      case SeriesStyle::Marker::kNone: return std::string();
      case SeriesStyle::Marker::kDot:
        return "<circle cx=\"" + Fmt(px) + "\" cy=\"" + Fmt(py) + "\" r=\"" + Fmt(r) + "\"/>";
      case SeriesStyle::Marker::kCircle:
        return "<circle cx=\"" + Fmt(px) + "\" cy=\"" + Fmt(py) + "\" r=\"" + Fmt(r) + "\" fill=\"none\"/>";
      case SeriesStyle::Marker::kCross:
        return "<path d=\"M" + Fmt(px - r) + ' ' + Fmt(py - r) + "L" + Fmt(px + r) + ' ' + Fmt(py + r) + "M" +
               Fmt(px - r) + ' ' + Fmt(py + r) + "L" + Fmt(px + r) + ' ' + Fmt(py - r) + "\" fill=\"none\"/>";
      case SeriesStyle::Marker::kDiamond:
        return "<path d=\"M" + Fmt(px) + ' ' + Fmt(py - r) + "L" + Fmt(px + r) + ' ' + Fmt(py) + "L" + Fmt(px) + ' ' +
               Fmt(py + r) + "L" + Fmt(px - r) + ' ' + Fmt(py) + "Z\"/>";
      case SeriesStyle::Marker::kStar: {
        std::string d = "M";
        for (int k = 0; k < 10; ++k) {
          const double a = -M_PI / 2 + k * M_PI / 5, rr = k % 2 ? 0.45 * r : r;
          if (k) d += 'L';
          d += Fmt(px + rr * std::cos(a)) + ' ' + Fmt(py + rr * std::sin(a));
        }
        return "<path d=\"" + d + "Z\"/>";
      }
    }
    return std::string();
  };
  for (const auto& s : series_) {
    const SeriesStyle& st = s.style;
    os << "<g fill=\"" << st.colour << "\" stroke=\"" << st.colour << "\" opacity=\"" << st.opacity << "\">";
    for (std::size_t k = 0; k < s.errors.size() && k < s.points.size(); ++k) {
      const auto [x, y] = s.points[k];
      const double e = s.errors[k];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(e)) continue;
      os << "<path d=\"M" << Fmt(X(x)) << ' ' << Fmt(Y(y - e)) << "L" << Fmt(X(x)) << ' ' << Fmt(Y(y + e)) << "M"
         << Fmt(X(x) - 3) << ' ' << Fmt(Y(y - e)) << "h6M" << Fmt(X(x) - 3) << ' ' << Fmt(Y(y + e))
         << "h6\" fill=\"none\" stroke-width=\"1\"/>";
    }
    if (st.line_width > 0) {
      std::string d;
      bool pen = false;
      for (const auto& [x, y] : s.points) {
        if (!std::isfinite(x) || !std::isfinite(y)) {
          pen = false;
          continue;
        }
        d += pen ? 'L' : 'M';
        d += Fmt(X(x)) + ' ' + Fmt(Y(y));
        pen = true;
      }
      if (st.closed && !d.empty()) d += "Z";
      os << "<path d=\"" << d << "\" stroke-width=\"" << st.line_width << "\""
         << (st.fill_opacity > 0 ? " fill-opacity=\"" + Fmt(st.fill_opacity) + "\"" : std::string(" fill=\"none\""))
         << "/>";
    }
    for (std::size_t k = 0; k < s.points.size(); ++k) {
      const auto [x, y] = s.points[k];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      if (k < s.values.size()) {
        const std::string c = ScaleColour(v1 > v0 ? (s.values[k] - v0) / (v1 - v0) : 0.5);
        os << "<g fill=\"" << c << "\" stroke=\"" << c << "\">" << marker(st, X(x), Y(y)) << "</g>";
      } else {
        os << marker(st, X(x), Y(y));
      }
    }
    os << "</g>\n";
  }
  os << "</svg>\n";
  double ly = height_ + 4;
  for (const auto& s : series_) {
    if (s.legend.empty()) continue;
    SeriesStyle st = s.style;
    st.size = std::max(3.5, std::min(st.size, 6.0));
    os << "<g fill=\"" << st.colour << "\" stroke=\"" << st.colour << "\">";
    if (st.marker == SeriesStyle::Marker::kNone) {
      os << "<line x1=\"" << left << "\" y1=\"" << ly + 5 << "\" x2=\"" << left + 16 << "\" y2=\"" << ly + 5
         << "\" stroke-width=\"2\"/>";
    } else {
      os << marker(st, left + 8, ly + 5);
    }
    os << "</g><text x=\"" << left + 24 << "\" y=\"" << ly + 9 << "\">" << Escape(s.legend) << "</text>\n";
    ly += 18;
  }
  if (colour_bar) {
    // The colour scale: a strip of 40 steps from the lowest to the highest value.
    const double w = std::min(260.0, pw), step = w / 40;
    for (int k = 0; k < 40; ++k) {
      os << "<rect x=\"" << Fmt(left + k * step) << "\" y=\"" << ly + 4 << "\" width=\"" << Fmt(step + 0.5)
         << "\" height=\"10\" fill=\"" << ScaleColour((k + 0.5) / 40) << "\"/>";
    }
    const double span = v1 > v0 ? v1 - v0 : 1;
    os << "\n<text x=\"" << left << "\" y=\"" << ly + 27 << "\">" << TickLabel(v0, span * 1e-3) << "</text><text x=\""
       << Fmt(left + w) << "\" y=\"" << ly + 27 << "\" text-anchor=\"end\">" << TickLabel(v1, span * 1e-3)
       << "</text><text x=\"" << Fmt(left + w + 10) << "\" y=\"" << ly + 13 << "\">" << Escape(colour_label_)
       << "</text>\n";
  }
  os << "</svg>\n";
  return os.str();
}

}  // namespace rehabopt
