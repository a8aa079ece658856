#include "handretarget/train/weight_average.h"

#include <algorithm>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

WeightEma::WeightEma(Module& module, double decay) : state_(module.named_state()), decay_(decay) {
  if (!(decay > 0.0 && decay < 1.0)) {
    throw ConfigError("training.ema_decay: " + std::to_string(decay) + " is outside (0, 1) (0 turns the average off)");
  }
  average_.reserve(state_.size());
  for (const auto& [name, value] : state_) average_.push_back(*value);
}

double WeightEma::decay_at(double decay, long t) {
  return std::min(decay, (1.0 + static_cast<double>(t)) / (10.0 + static_cast<double>(t)));
}

void WeightEma::update() {
  if (applied_) throw TrainingError("WeightEma::update: the average is in the module; restore() first");
  ++updates_;
  const float d = static_cast<float>(decay_at(decay_, updates_));
  for (std::size_t i = 0; i < state_.size(); ++i) {
    average_[i] = d * average_[i] + (1.0f - d) * (*state_[i].second);
  }
}

void WeightEma::apply() {
  if (applied_) throw TrainingError("WeightEma::apply: the average is already in the module");
  raw_.resize(state_.size());
  for (std::size_t i = 0; i < state_.size(); ++i) {
    raw_[i] = *state_[i].second;
    *state_[i].second = average_[i];
  }
  applied_ = true;
}

void WeightEma::restore() {
  if (!applied_) return;
  for (std::size_t i = 0; i < state_.size(); ++i) *state_[i].second = raw_[i];
  applied_ = false;
}

}  // namespace handretarget
