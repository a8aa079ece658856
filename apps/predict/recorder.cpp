#include "recorder.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>

#include <nlohmann/json.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/paths.h"

namespace handretarget::app {

namespace {

// Non-finite values as both CSV readers (the C++ one and the C# GloveRecording) read them,
// whatever a NaN's sign or payload: NaN, Infinity, -Infinity. False for a finite value.
bool append_non_finite(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "NaN";
  } else if (std::isinf(v)) {
    out += v > 0 ? "Infinity" : "-Infinity";
  } else {
    return false;
  }
  return true;
}

// Shortest round-trip text (std::to_chars, locale-independent).
void append_number(std::string& out, double v) {
  if (append_non_finite(out, v)) return;
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, v);
  out.append(b, r.ptr);
}

void append_float(std::string& out, float v) {
  if (append_non_finite(out, v)) return;
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, v);
  out.append(b, r.ptr);
}

std::string join(const std::string& dir, const std::string& name) {
  return utf8_name(utf8_path(dir) / utf8_path(name));
}

}  // namespace

std::string session_stem(std::chrono::system_clock::time_point start, const char* side, std::uint64_t n) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(start.time_since_epoch()).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
#ifdef _WIN32
  tm = *std::gmtime(&secs);  // the server's one thread is its only caller
#else
  gmtime_r(&secs, &tm);
#endif
  char b[96];
  std::snprintf(b, sizeof b, "%04d%02d%02dT%02d%02d%02d.%03dZ-%s-%llu", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000), side, static_cast<unsigned long long>(n));
  return b;
}

SessionRecorder::SessionRecorder(const std::string& dir, std::chrono::system_clock::time_point start, std::uint64_t n,
                                 int version, const HelloOptions& options, const HandLayout& layout,
                                 const std::string& model)
    : file_(join(dir, session_stem(start, side_name(options.side), n) + ".csv")) {
  // The options first, so that a CSV file always has its description beside it.
  const std::string stem = session_stem(start, side_name(options.side), n);
  nlohmann::json j = {{"protocol", version},
                      {"side", side_name(options.side)},
                      {"mirror", options.mirror},
                      {"smooth", options.smooth},
                      {"min_cutoff_hz", options.min_cutoff_hz},
                      {"beta", options.beta},
                      {"timestamps", options.timestamps},
                      {"model", model},
                      {"connection", n},
                      {"csv", stem + ".csv"}};
  NewFile meta(join(dir, stem + ".json"));
  meta.append(j.dump(2) + "\n");
  std::string header = "TimeStamp, ";
  for (const std::string& c : layout.angle_columns()) header += c + ",";
  for (const std::string& c : kInputColumns) header += c + ",";
  header += "SenderTime,Status\n";
  file_.append(header);
  buf_.reserve(kBufferBytes + 4096);
}

void SessionRecorder::row(double arrival_s, double sender_s, const RequestInputs& raw, int status,
                          std::span<const float> angles) {
  append_number(buf_, arrival_s);
  buf_ += ',';
  for (float a : angles) {
    append_float(buf_, a);
    buf_ += ',';
  }
  for (float v : raw) {
    append_float(buf_, v);
    buf_ += ',';
  }
  if (!std::isnan(sender_s)) append_number(buf_, sender_s);
  buf_ += ',';
  if (status >= 0) append_number(buf_, status);
  buf_ += '\n';
  ++rows_;
  if (buf_.size() >= kBufferBytes) flush();
}

void SessionRecorder::flush() {
  if (buf_.empty()) return;
  file_.append(buf_);
  buf_.clear();
}

}  // namespace handretarget::app
