#include "handretarget/train/lr_schedule.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace handretarget {

float cosine_warmup_lr(float base_lr, int epoch, int epochs, int warmup_epochs) {
  if (warmup_epochs > 0 && epoch <= warmup_epochs) {
    return base_lr * static_cast<float>(epoch) / static_cast<float>(warmup_epochs);
  }
  const double span = std::max(1, epochs - warmup_epochs);
  const double t = std::clamp(static_cast<double>(epoch - warmup_epochs - 1) / span, 0.0, 1.0);
  return static_cast<float>(base_lr * 0.5 * (1.0 + std::cos(std::numbers::pi * t)));
}

}  // namespace handretarget
