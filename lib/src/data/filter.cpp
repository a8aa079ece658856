#include "handretarget/data/filter.h"

#include <charconv>
#include <cmath>
#include <limits>

#include "handretarget/core/errors.h"

namespace handretarget {

std::vector<char> zscore_keep_mask(const Eigen::MatrixXd& angles, double threshold) {
  if (!std::isfinite(threshold) || !(threshold > 0.0)) {
    throw ConfigError("z-score filter: threshold must be positive and finite, got " + std::to_string(threshold));
  }
  const Eigen::Index n = angles.rows();
  std::vector<char> keep(n, 1);
  if (n == 0) return keep;
  for (Eigen::Index c = 0; c < angles.cols(); ++c) {
    const double mean = angles.col(c).mean();
    const double sd = std::sqrt((angles.col(c).array() - mean).square().sum() / static_cast<double>(n));
    if (!(sd > 10.0 * std::numeric_limits<double>::epsilon() * std::abs(mean))) continue;
    for (Eigen::Index r = 0; r < n; ++r) {
      // Not finite (|z| is NaN) drops too: a NaN angle is never a row to learn from.
      const double z = std::abs(angles(r, c) - mean) / sd;
      if (!(z < threshold)) keep[r] = 0;
    }
  }
  return keep;
}

FilterReport zscore_filter(const std::vector<Recording>& recordings, double threshold) {
  FilterReport report;
  report.threshold = threshold;
  for (const Recording& r : recordings) {
    std::vector<char> keep = zscore_keep_mask(r.angles, threshold);
    FilterCounts c{r.source, r.rows(), 0};
    for (char k : keep) c.kept += k;
    report.rows += c.rows;
    report.kept += c.kept;
    report.keep.push_back(std::move(keep));
    report.counts.push_back(std::move(c));
  }
  return report;
}

Recording keep_rows(const Recording& rec, const std::vector<char>& keep) {
  if (static_cast<long>(keep.size()) != rec.rows()) {
    throw ShapeError("keep_rows: mask has " + std::to_string(keep.size()) + " entries, " + rec.source +
                     " has " + std::to_string(rec.rows()) + " rows");
  }
  long n = 0;
  for (char k : keep) n += k ? 1 : 0;
  Recording out;
  out.source = rec.source;
  out.layout = rec.layout;
  out.warnings = rec.warnings;
  out.inputs.resize(n, rec.inputs.cols());
  out.angles.resize(n, rec.angles.cols());
  long o = 0;
  for (long i = 0; i < rec.rows(); ++i) {
    if (!keep[i]) continue;
    out.inputs.row(o) = rec.inputs.row(i);
    out.angles.row(o) = rec.angles.row(i);
    if (!rec.timestamps.empty()) out.timestamps.push_back(rec.timestamps[i]);
    if (!rec.lines.empty()) out.lines.push_back(rec.lines[i]);
    ++o;
  }
  return out;
}

FilterReport filter_recordings(std::vector<Recording>& recordings, double threshold) {
  FilterReport report = zscore_filter(recordings, threshold);
  for (std::size_t f = 0; f < recordings.size(); ++f) recordings[f] = keep_rows(recordings[f], report.keep[f]);
  return report;
}

std::vector<long> kept_indices(const Dataset& data, const FilterReport& report) {
  std::vector<long> out;
  for (long i = 0; i < data.size(); ++i) {
    const int f = data.file_index[i];
    const long r = data.row_in_file[i];
    if (f < 0 || f >= static_cast<int>(report.keep.size()) || r < 0 ||
        r >= static_cast<long>(report.keep[f].size())) {
      throw ShapeError("kept_indices: dataset row " + std::to_string(i) + " refers to file " +
                       std::to_string(f) + " row " + std::to_string(r) + ", which the report does not cover");
    }
    if (report.keep[f][r]) out.push_back(i);
  }
  return out;
}

std::string FilterReport::summary() const {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, threshold);
  std::string s = "z-score filter (|z| >= " + std::string(buf, r.ptr) + " drops):";
  for (const auto& c : counts) {
    s += " " + c.source + " " + std::to_string(c.rows) + " -> " + std::to_string(c.kept) + " (" +
         std::to_string(c.dropped()) + " dropped);";
  }
  return s + " total " + std::to_string(rows) + " -> " + std::to_string(kept);
}

}  // namespace handretarget
