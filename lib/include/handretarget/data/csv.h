// Glove recordings: load, validate and write the Unity logger's CSV files.
//
// The header decides everything: names are trimmed of spaces; the joint columns present give the
// layout (each finger needs all 9 columns Joint{1,2,3}{F}{x,y,z}); columns are mapped by name, so
// their order in the file is free. Angles are degrees, wrapped into (-180, 180]; inputs are the
// four glove scalars in [0, 1]; TimeStamp (optional) is seconds. See docs/data-format.md.
//
// Throws ParseError "file:line: column 'Name': what" for bad content (nothing half-loaded is ever
// returned) and IoError when a file cannot be read or written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "handretarget/core/file_io.h"
#include "handretarget/data/hand_layout.h"

namespace handretarget {

// What a CSV reader reads at most (docs/data-format.md): a line of 64 KiB (a real row is about
// 330 bytes, a five-finger row at full precision under 2 KiB), a file of 1 GiB (the largest
// real recording is 3.2 MB; 1 GiB is about 46 hours at 20 Hz: split longer ones into files).
inline constexpr ReadLimit kCsvReadLimit{"a CSV file", 1ull << 30, 64ull << 10};

// TimeStamp rules, for every reader of glove CSV files (this one and serve/glove_inputs.h): a
// finite number of seconds, never decreasing; a step between consecutive rows is 0 (a repeated
// stamp) or at least kMinTimeStepS. A smaller step is no real frame interval (the glove logs
// at 20 Hz) and would overflow a rate such as angle / dt (the smoothing filter's speed).
inline constexpr double kMinTimeStepS = 1e-6;
// "" or what is wrong with stamp t after the previous row's prev (at previous_line; pass
// first = true for the first row), as "column 'TimeStamp': ..." for a "file:line: " prefix.
std::string time_stamp_problem(double t, bool first, double prev, long previous_line);

struct CsvOptions {
  // Inputs in [-tol, 1 + tol] are accepted and clamped to [0, 1]; beyond that is an error.
  double input_tolerance = 1e-3;
  // Old logs have no ThumbAbduction column. If true, fill it with missing_abduction_value and
  // add a warning to the Recording; if false (default) a missing ThumbAbduction is an error.
  bool allow_missing_abduction = false;
  double missing_abduction_value = 0.5;
  // If true, a bad data row (bad cell, ragged, out-of-range input, time going backwards, blank
  // line inside the data) is dropped and its error message goes to Recording::warnings instead
  // of being thrown. Header problems always throw; so does a file left with no rows.
  bool skip_bad_rows = false;
};

struct Recording {
  std::string source;               // the path or name given to the loader
  HandLayout layout;
  Eigen::MatrixXd inputs;           // [N, 4] ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction
  Eigen::MatrixXd angles;           // [N, n_angles] degrees, layout order, in (-180, 180]
  std::vector<double> timestamps;   // [N] seconds; empty if the file has no TimeStamp column
  std::vector<long> lines;          // [N] 1-based source line of each row
  std::vector<std::string> warnings;  // things the loader did that the user should know about
  // The bytes parsed, as read once (a pipe cannot be read again): the lineage a model records.
  std::string source_sha256;        // lower-case hex
  std::uint64_t source_bytes = 0;

  long rows() const { return static_cast<long>(inputs.rows()); }
};

// Reads and validates a file. IoError if it cannot be read, ParseError for bad content.
Recording load_recording(const std::string& path, const CsvOptions& options = {});

// Same as load_recording on bytes in memory; name is used in messages and as Recording::source.
Recording parse_recording(const std::string& name, const char* begin, const char* end,
                          const CsvOptions& options = {});

// Writes the Unity logger format: "TimeStamp, Joint1Tx,Joint1Ty,...,ThumbAbduction" when the
// recording has timestamps, "Joint1Tx,Joint1Ty,...,ThumbAbduction" otherwise; '\n' line ends;
// each number printed in the shortest form that reads back to exactly the same double, with a
// '.' decimal point whatever the locale. Written atomically (core/file_io.h: a unique temporary
// renamed over path), so a reader never sees a half-written file; IoError naming path if the
// write fails. ShapeError if the recording's parts disagree in size.
void write_recording(const std::string& path, const Recording& recording);

// Loads every file; they must all have the same layout (ParseError naming both files).
std::vector<Recording> load_recordings(const std::vector<std::string>& paths,
                                       const CsvOptions& options = {});

// Angle in degrees wrapped into (-180, 180]; 180 stays 180 and -180 becomes 180.
double wrap_degrees(double deg);
// Float version; guards the float rounding of e.g. -179.99999999 to -180.0f.
float wrap_degrees(float deg);

}  // namespace handretarget
