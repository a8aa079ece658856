// The small set of exceptions the library throws. Every message says where and what.
#pragma once

#include <stdexcept>
#include <string>

namespace handretarget {

// An op or module got tensors whose shapes do not fit; the message names the op and both shapes.
class ShapeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A file or stream has content we cannot accept; the message names file, line/column or byte offset.
class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file could not be opened, read, written or renamed.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A configuration key or value is wrong; the message names the key.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Training cannot go on (e.g. the loss became NaN or Inf); the message names the step.
class TrainingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace handretarget
