// serve --record DIR: one CSV file per connection, in the Unity logger's format plus reply
// columns, and a JSON file beside it with the connection's options (docs/wire-protocol.md,
// "Recording").
//
// Columns: TimeStamp (arrival, seconds since the connection was accepted, steady clock), the
// layout's angle columns (the replies, degrees), the 4 inputs as received (before the input
// policy: NaN, Infinity, -Infinity as such), SenderTime (v2 with timestamps: the sender's f64 time; else empty),
// Status (v2: the reply's status byte; v1: empty). Rows are buffered in memory and handed to
// the OS by flush(), which the server calls at least every second, so a killed server loses at
// most the last second of rows; the header is written when the file is created.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>

#include "handretarget/core/new_file.h"
#include "handretarget/data/hand_layout.h"
#include "handretarget/serve/hello.h"

namespace handretarget::app {

class SessionRecorder {
 public:
  // Creates DIR/<start UTC, e.g. 20261221T233012.345Z>-<side>-<n>.csv and .json, never over an
  // existing file (IoError naming it). options: the connection's (v1: the server's defaults and
  // side unspecified); version: 1 or 2; model: the model summary.
  SessionRecorder(const std::string& dir, std::chrono::system_clock::time_point start, std::uint64_t n, int version,
                  const HelloOptions& options, const HandLayout& layout, const std::string& model);

  // One request and its reply. sender_s: NaN if the frame had no time; status < 0: none (v1).
  void row(double arrival_s, double sender_s, const RequestInputs& raw, int status, std::span<const float> angles);
  // Hands the buffered rows to the OS. IoError if the write fails.
  void flush();
  const std::string& path() const { return file_.path(); }
  std::uint64_t rows() const { return rows_; }

 private:
  static constexpr std::size_t kBufferBytes = 64 * 1024;
  NewFile file_;
  std::string buf_;
  std::uint64_t rows_ = 0;
};

// "<start>-<side>-<n>" for a connection (no directory, no extension).
std::string session_stem(std::chrono::system_clock::time_point start, const char* side, std::uint64_t n);

}  // namespace handretarget::app
