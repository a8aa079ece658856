// Model-ready rows: windows of the last `context` glove frames and the angles at the newest one.
//
// For context T, row t of a recording has inputs [f(t-T+1), ..., f(t)] (oldest first), each f
// the 4 glove inputs, flattened to 4*T numbers; the first T-1 rows of a recording repeat its
// first frame as padding. Windows never cross recordings. Angles are degrees, layout order.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "handretarget/data/csv.h"

namespace handretarget {

struct Dataset {
  Eigen::MatrixXd inputs;         // [N, 4*context]
  Eigen::MatrixXd angles;         // [N, n_angles] target at the newest frame
  std::vector<int> file_index;    // [N] which recording each row came from
  std::vector<long> row_in_file;  // [N] row of that recording (0-based; Recording::lines maps to source lines)
  int context = 1;

  long size() const { return static_cast<long>(inputs.rows()); }
};

// All rows of all recordings, in order. ConfigError if context < 1; ShapeError if the
// recordings have different angle counts.
Dataset make_windows(const std::vector<Recording>& recordings, int context);

// The rows at `indices`, in that order (repeats allowed). ShapeError for an index out of range.
Dataset subset(const Dataset& data, const std::vector<long>& indices);

}  // namespace handretarget
