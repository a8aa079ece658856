#include "handretarget/io/model_checkpoint.h"

#include <filesystem>
#include <system_error>

#include "handretarget/core/errors.h"
#include "handretarget/core/paths.h"

namespace handretarget {

std::string partial_model_path(const std::string& out) { return out + ".partial"; }

void save_partial_model(const std::string& out, const TrainedModel& m) {
  save_trained_model(partial_model_path(out), m);
}

void save_finished_model(const std::string& out, const TrainedModel& m) {
  save_trained_model(out, m);
  std::error_code ignored;  // documented: a stale checkpoint may stay
  std::filesystem::remove(utf8_path(partial_model_path(out)), ignored);
}

bool is_complete_model(const TrainedModel& m) {
  if (!m.training.is_object()) return true;
  const auto it = m.training.find("complete");
  return it == m.training.end() || !it->is_boolean() || it->get<bool>();
}

void require_complete_model(const TrainedModel& m, const std::string& name, const std::string& allow_hint) {
  if (is_complete_model(m)) return;
  std::string epoch;
  if (const auto it = m.training.find("best_epoch"); it != m.training.end() && it->is_number_integer()) {
    epoch = ", best epoch " + std::to_string(it->get<long>());
  }
  throw ConfigError(name + ": the model is an unfinished training run's checkpoint (complete: false" + epoch +
                    "); finish the training, or " + allow_hint + " to use it anyway");
}

}  // namespace handretarget
