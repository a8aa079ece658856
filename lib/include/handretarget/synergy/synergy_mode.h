// Which way postural synergies entered training (train/synergy_config.h describes each mode).
// The model file records it (io/trained_model.h), so the type lives here, below io; configs and
// files name it through kSynergyModeNames.
#pragma once

#include "handretarget/core/json_reader.h"

namespace handretarget {

enum class SynergyMode { kNone, kPcaOutput, kPcaLoss, kAeLatent };
inline constexpr EnumName<SynergyMode> kSynergyModeNames[] = {{SynergyMode::kNone, "none"},
                                                              {SynergyMode::kPcaOutput, "pca-output"},
                                                              {SynergyMode::kPcaLoss, "pca-loss"},
                                                              {SynergyMode::kAeLatent, "ae-latent"}};

}  // namespace handretarget
