#include "handretarget/data/dataset.h"

#include <algorithm>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

Dataset make_windows(const std::vector<Recording>& recordings, int context) {
  if (context < 1) throw ConfigError("make_windows: context must be >= 1, got " + std::to_string(context));
  Dataset d;
  d.context = context;
  long total = 0;
  for (const Recording& r : recordings) {
    if (r.inputs.cols() != kGloveInputs || r.angles.rows() != r.inputs.rows() ||
        r.angles.cols() != recordings.front().angles.cols()) {
      throw ShapeError("make_windows: " + r.source + " has inputs [" + std::to_string(r.inputs.rows()) +
                       "," + std::to_string(r.inputs.cols()) + "] and angles [" +
                       std::to_string(r.angles.rows()) + "," + std::to_string(r.angles.cols()) +
                       "]; expected [N,4] and [N," + std::to_string(recordings.front().angles.cols()) +
                       "] like " + recordings.front().source);
    }
    total += r.rows();
  }
  const Eigen::Index n_angles = recordings.empty() ? 0 : recordings.front().angles.cols();
  d.inputs.resize(total, kGloveInputs * context);
  d.angles.resize(total, n_angles);
  d.file_index.reserve(total);
  d.row_in_file.reserve(total);
  long out = 0;
  for (std::size_t f = 0; f < recordings.size(); ++f) {
    const Recording& r = recordings[f];
    for (long t = 0; t < r.rows(); ++t, ++out) {
      for (int k = 0; k < context; ++k) {
        // Slot k holds frame t - (context-1) + k; before the start, the first frame.
        const long src = std::max(0L, t - (context - 1) + k);
        d.inputs.block(out, k * kGloveInputs, 1, kGloveInputs) = r.inputs.row(src);
      }
      d.angles.row(out) = r.angles.row(t);
      d.file_index.push_back(static_cast<int>(f));
      d.row_in_file.push_back(t);
    }
  }
  return d;
}

Dataset subset(const Dataset& data, const std::vector<long>& indices) {
  Dataset d;
  d.context = data.context;
  const long n = static_cast<long>(indices.size());
  d.inputs.resize(n, data.inputs.cols());
  d.angles.resize(n, data.angles.cols());
  d.file_index.reserve(n);
  d.row_in_file.reserve(n);
  for (long k = 0; k < n; ++k) {
    const long i = indices[k];
    if (i < 0 || i >= data.size()) {
      throw ShapeError("subset: index " + std::to_string(i) + " (position " + std::to_string(k) +
                       ") is outside [0, " + std::to_string(data.size()) + ")");
    }
    d.inputs.row(k) = data.inputs.row(i);
    d.angles.row(k) = data.angles.row(i);
    d.file_index.push_back(data.file_index[i]);
    d.row_in_file.push_back(data.row_in_file[i]);
  }
  return d;
}

}  // namespace handretarget
