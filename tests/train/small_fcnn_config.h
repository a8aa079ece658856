// The training config the quality-lever tests share: a small two-layer FCNN trained for a few
// epochs on one thread (so runs are bit-reproducible and fast).
#pragma once

#include "handretarget/train/config.h"

namespace handretarget::test {

inline TrainConfig small_fcnn_config(int epochs, int width) {
  TrainConfig c;
  c.epochs = epochs;
  c.threads = 1;
  c.model = {{"type", "fcnn"}, {"hidden", {width, width}}, {"between", {"batchnorm", "dropout"}}};
  return c;
}

}  // namespace handretarget::test
