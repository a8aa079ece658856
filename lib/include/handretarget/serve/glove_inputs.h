// Reads only the glove inputs (and TimeStamp, if present) from a Unity-logger CSV file, for
// batch prediction on recordings that have no joint-angle columns. load_recording needs the
// angle columns; this reader needs only ThumbClosure, IndexClosure, MiddleClosure and
// ThumbAbduction, maps columns by their trimmed header names and ignores every other column.
//
// Cells must parse as numbers ('.' decimal point; "nan"/"inf" are read as such so the caller's
// input policy can deal with them), except TimeStamp, which follows data/csv.h's rules (finite,
// never decreasing, steps 0 or at least kMinTimeStepS). Throws IoError if the file cannot be read and ParseError
// "file:line: column 'Name': what" for a missing column, a ragged row or a bad cell.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace handretarget {

struct GloveInputs {
  std::string source;
  Eigen::MatrixXd inputs;          // [N, 4] in model-input order, as written in the file
  std::vector<double> timestamps;  // [N] seconds; empty without a TimeStamp column
  std::vector<long> lines;         // [N] 1-based source line of each row

  long rows() const { return static_cast<long>(inputs.rows()); }
};

GloveInputs read_glove_inputs(const std::string& path);
GloveInputs parse_glove_inputs(const std::string& name, const char* begin, const char* end);

}  // namespace handretarget
