// Minimal SVG charts for reports: line charts (loss curves) and grouped bar charts (per-joint
// errors). Self-contained files that any browser or Markdown viewer shows.
#pragma once

#include <string>
#include <vector>

namespace handretarget {

struct Series {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
};

struct LineChartOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_y = false;
  int width = 720;
  int height = 400;
};
std::string line_chart_svg(const std::vector<Series>& series, const LineChartOptions& options);

struct BarChartOptions {
  std::string title;
  std::string y_label;
  int width = 0;  // 0: grows with the number of categories
  int height = 420;
};
// values[s][c]: series s at category c; one colour per series.
std::string bar_chart_svg(const std::vector<std::string>& categories,
                          const std::vector<std::string>& series_names,
                          const std::vector<std::vector<double>>& values,
                          const BarChartOptions& options);

}  // namespace handretarget
