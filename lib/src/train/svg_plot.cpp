#include "handretarget/train/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace handretarget {

namespace {
const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                          "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

std::string esc(const std::string& s) {
  std::string o;
  for (char ch : s) {
    switch (ch) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += ch;
    }
  }
  return o;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// "Nice" tick positions covering [lo, hi].
std::vector<double> ticks(double lo, double hi, int target = 6) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(v);
  return t;
}
}  // namespace

std::string line_chart_svg(const std::vector<Series>& series, const LineChartOptions& o) {
  const double left = 70, right = 160, top = 40, bottom = 50;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto ty = [&](double y) { return o.log_y ? std::log10(std::max(y, 1e-300)) : y; };
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i]) || (o.log_y && s.y[i] <= 0)) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, ty(s.y[i]));
      y1 = std::max(y1, ty(s.y[i]));
    }
  }
  if (!std::isfinite(x0)) { x0 = 0; x1 = 1; y0 = 0; y1 = 1; }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) { y1 = y0 + 1; }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * pw; };
  auto py = [&](double y) { return top + (1.0 - (ty(y) - y0) / (y1 - y0)) * ph; };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"" << o.width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << esc(o.title) << "</text>\n";
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double t : ticks(x0, x1)) {
    s << "<line x1=\"" << px(t) << "\" y1=\"" << top + ph << "\" x2=\"" << px(t) << "\" y2=\"" << top + ph + 5 << "\" stroke=\"#444\"/>"
      << "<text x=\"" << px(t) << "\" y=\"" << top + ph + 18 << "\" text-anchor=\"middle\">" << num(t) << "</text>\n";
  }
  for (double t : ticks(y0, y1)) {
    const double yy = top + (1.0 - (t - y0) / (y1 - y0)) * ph;
    s << "<line x1=\"" << left << "\" y1=\"" << yy << "\" x2=\"" << left + pw << "\" y2=\"" << yy << "\" stroke=\"#ddd\"/>"
      << "<text x=\"" << left - 6 << "\" y=\"" << yy + 4 << "\" text-anchor=\"end\">" << num(o.log_y ? std::pow(10.0, t) : t) << "</text>\n";
  }
  s << "<text x=\"" << left + pw / 2 << "\" y=\"" << o.height - 10 << "\" text-anchor=\"middle\">" << esc(o.x_label) << "</text>\n";
  s << "<text transform=\"translate(16," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << esc(o.y_label)
    << (o.log_y ? " (log)" : "") << "</text>\n";
  for (std::size_t k = 0; k < series.size(); ++k) {
    const auto& sr = series[k];
    const char* col = kColours[k % 10];
    s << "<polyline fill=\"none\" stroke=\"" << col << "\" stroke-width=\"1.5\" points=\"";
    for (std::size_t i = 0; i < sr.x.size() && i < sr.y.size(); ++i) {
      if (!std::isfinite(sr.y[i]) || (o.log_y && sr.y[i] <= 0)) continue;
      s << px(sr.x[i]) << "," << py(sr.y[i]) << " ";
    }
    s << "\"/>\n";
    const double ly = top + 14 + 18.0 * static_cast<double>(k);
    s << "<line x1=\"" << left + pw + 10 << "\" y1=\"" << ly << "\" x2=\"" << left + pw + 30 << "\" y2=\"" << ly
      << "\" stroke=\"" << col << "\" stroke-width=\"3\"/><text x=\"" << left + pw + 35 << "\" y=\"" << ly + 4 << "\">"
      << esc(sr.name) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::string bar_chart_svg(const std::vector<std::string>& categories,
                          const std::vector<std::string>& series_names,
                          const std::vector<std::vector<double>>& values, const BarChartOptions& o) {
  const double left = 70, right = 20, top = 60, bottom = 90;
  const std::size_t nc = categories.size(), ns = std::max<std::size_t>(1, series_names.size());
  const double group = std::max(14.0, 6.0 * static_cast<double>(ns) + 6.0);
  const int width = o.width > 0 ? o.width : static_cast<int>(left + right + group * static_cast<double>(nc) + 10);
  const double pw = width - left - right, ph = o.height - top - bottom;
  double ymax = 0;
  for (const auto& v : values) {
    for (double x : v) {
      if (std::isfinite(x)) ymax = std::max(ymax, x);
    }
  }
  if (ymax <= 0) ymax = 1;
  const auto tk = ticks(0, ymax * 1.05);
  const double ytop = tk.empty() ? ymax : std::max(tk.back(), ymax);
  auto py = [&](double y) { return top + (1.0 - y / ytop) * ph; };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << o.height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"" << width / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"15\">" << esc(o.title) << "</text>\n";
  for (double t : tk) {
    s << "<line x1=\"" << left << "\" y1=\"" << py(t) << "\" x2=\"" << left + pw << "\" y2=\"" << py(t)
      << "\" stroke=\"#ddd\"/><text x=\"" << left - 6 << "\" y=\"" << py(t) + 4 << "\" text-anchor=\"end\">" << num(t) << "</text>\n";
  }
  s << "<text transform=\"translate(16," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << esc(o.y_label) << "</text>\n";
  const double step = pw / static_cast<double>(std::max<std::size_t>(1, nc));
  const double bw = std::max(1.0, (step - 4.0) / static_cast<double>(ns));
  for (std::size_t c = 0; c < nc; ++c) {
    const double gx = left + step * static_cast<double>(c) + 2.0;
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (c >= values[k].size() || !std::isfinite(values[k][c])) continue;
      const double v = values[k][c];
      s << "<rect x=\"" << gx + bw * static_cast<double>(k) << "\" y=\"" << py(v) << "\" width=\"" << bw
        << "\" height=\"" << (top + ph - py(v)) << "\" fill=\"" << kColours[k % 10] << "\"><title>"
        << esc(categories[c]) << " " << esc(k < series_names.size() ? series_names[k] : "") << ": " << num(v)
        << "</title></rect>\n";
    }
    const double cx = gx + step / 2.0;
    s << "<text transform=\"translate(" << cx << "," << top + ph + 8 << ") rotate(60)\" text-anchor=\"start\">"
      << esc(categories[c]) << "</text>\n";
  }
  s << "<line x1=\"" << left << "\" y1=\"" << top + ph << "\" x2=\"" << left + pw << "\" y2=\"" << top + ph << "\" stroke=\"#444\"/>\n";
  for (std::size_t k = 0; k < series_names.size(); ++k) {
    const double lx = left + 10 + 170.0 * static_cast<double>(k);
    s << "<rect x=\"" << lx << "\" y=\"32\" width=\"12\" height=\"12\" fill=\"" << kColours[k % 10] << "\"/><text x=\""
      << lx + 16 << "\" y=\"42\">" << esc(series_names[k]) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace handretarget
