#include "handretarget/train/config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <utility>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"
#include "handretarget/data/encoding.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/train/losses.h"
#include "handretarget/train/option_limits.h"

namespace handretarget {

int default_training_threads() {
  const unsigned hw = std::thread::hardware_concurrency();  // 0 when unknown
  return std::clamp(static_cast<int>(hw), 1, kDefaultTrainingThreadsCap);
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
std::string quoted(const char* s) { return std::string("\"") + s + "\""; }

// A key that only matters in another mode, given a value that would change something there:
// refused rather than accepted and ignored. Keys at their defaults pass, so a config written
// by to_json (every key, as model headers keep it) reads back.
std::string ignored(const std::string& value, const std::string& because, const std::string& hint) {
  return "is set (to " + value + ") but does nothing because " + because + "; remove it, or " + hint;
}
}  // namespace

TrainConfig TrainConfig::from_json(const nlohmann::json& j, const std::string& source) {
  const TrainConfig kDefaults;
  TrainConfig c;
  JsonReader r(j, source);
  r.get<std::string>("description", "");
  const std::string protocol = r.get_choice("protocol", "clean", {"clean", "published"});
  if (protocol == "published") {
    c.selection = Selection::kTest;
    c.statistics = Statistics::kAll;
  }
  if (r.has("model")) {
    c.model = r.raw("model");
    if (!c.model.is_object()) r.fail("model", "expected an object such as {\"type\": \"fcnn\"}");
  }
  if (r.has("encoding")) {
    c.encoding = r.raw("encoding");
    if (!c.encoding.is_object()) r.fail("encoding", "expected an object such as {\"name\": \"euler-sincos\"}");
  }
  {
    JsonReader d = r.child("data");
    c.context = d.get_int("context", c.context, 1, kMaxContext);
    c.filter = d.get<bool>("filter", c.filter);
    c.zscore_threshold = d.get_number("zscore_threshold", c.zscore_threshold, Range::open_closed(0, 100));
    c.filter_test = d.get_enum("filter_test", c.filter_test, kFilterTestNames);
    c.input_tolerance = d.get_number("input_tolerance", c.input_tolerance, Range::closed_open(0, 0.5));
    d.finish();
    if (!c.filter) {
      if (c.zscore_threshold != kDefaults.zscore_threshold) {
        d.fail("zscore_threshold", ignored(format_number(c.zscore_threshold), "data.filter is false (no outlier filter)",
                                           "set data.filter to true"));
      }
      if (c.filter_test != kDefaults.filter_test) {
        d.fail("filter_test", ignored(quoted(enum_name(c.filter_test, kFilterTestNames)),
                                      "data.filter is false (no outlier filter)", "set data.filter to true"));
      }
    }
  }
  {
    JsonReader s = r.child("split");
    c.split = s.get_enum("mode", c.split, kConfigSplitNames);
    c.test_fraction = s.get_number("test_fraction", c.test_fraction, Range::open(0, 1));
    c.validation_fraction = s.get_number("validation_fraction", c.validation_fraction, Range::closed_open(0, 1));
    c.split_seed = s.get<std::uint64_t>("seed", c.split_seed);
    c.selection = s.get_enum("selection", c.selection, kSelectionNames);
    c.statistics = s.get_enum("statistics", c.statistics, kStatisticsNames);
    s.finish();
    if (c.selection == Selection::kValidation && c.validation_fraction == 0) {
      s.fail("validation_fraction", "must be > 0 when selection is \"validation\"");
    }
    // 0 says what selection "test" does (no validation part), so it passes too.
    if (c.selection == Selection::kTest && c.validation_fraction != 0 &&
        c.validation_fraction != kDefaults.validation_fraction) {
      s.fail("validation_fraction", ignored(format_number(c.validation_fraction),
                                            "split.selection is \"test\" (no validation part is carved out)",
                                            "set split.selection to \"validation\""));
    }
    if (c.split == SplitMode::kTime && c.split_seed != kDefaults.split_seed) {
      s.fail("seed", ignored(std::to_string(c.split_seed), "split.mode is \"time\" (contiguous blocks, no draw)",
                             "set split.mode to \"random\""));
    }
    if (c.statistics == Statistics::kAll && c.filter && c.filter_test != kDefaults.filter_test) {
      r.fail("data.filter_test", ignored(quoted(enum_name(c.filter_test, kFilterTestNames)),
                                         "split.statistics is \"all\" (each file is filtered before the split)",
                                         "set split.statistics to \"train\""));
    }
  }
  {
    JsonReader t = r.child("training");
    c.epochs = t.get_int("epochs", c.epochs, 1, kMaxEpochs);
    c.batch_size = t.get_int("batch_size", c.batch_size, 2, kMaxBatchSize);  // BatchNorm needs two rows
    c.adam.lr = static_cast<float>(t.get_number("lr", c.adam.lr, kLearningRate));
    c.adam.weight_decay = static_cast<float>(t.get_number("weight_decay", c.adam.weight_decay, kWeightDecay));
    // torch's bounds: beta = 1 would divide by 1 - beta^t = 0 in the bias correction.
    c.adam.beta1 = static_cast<float>(t.get_number("beta1", c.adam.beta1, Range::closed_open(0, 1)));
    c.adam.beta2 = static_cast<float>(t.get_number("beta2", c.adam.beta2, Range::closed_open(0, 1)));
    // eps guards sqrt(v) = 0 (a parameter whose gradient was always 0): it must be positive.
    c.adam.eps = static_cast<float>(t.get_number("adam_eps", c.adam.eps, Range::open_closed(0, 1)));
    {
      JsonReader p = t.child("plateau");
      c.plateau.patience = p.get_int("patience", c.plateau.patience, 0, kMaxEpochs);
      c.plateau.factor = static_cast<float>(p.get_number("factor", c.plateau.factor, Range::open(0, 1)));
      c.plateau.min_lr = static_cast<float>(p.get_number("min_lr", c.plateau.min_lr, Range::closed(0, 1)));
      c.plateau.threshold = static_cast<float>(p.get_number("threshold", c.plateau.threshold, Range::closed_open(0, 1)));
      p.finish();
    }
    c.schedule = t.get_enum("schedule", c.schedule, kScheduleNames);
    c.warmup_epochs = t.get_int("warmup_epochs", c.warmup_epochs, 0, kMaxEpochs);
    c.seed = t.get<std::uint64_t>("seed", c.seed);
    c.loss = t.get_enum("loss", c.loss, kLossNames);
    c.sin_weight = t.get_number("sin_weight", c.sin_weight, kLossWeight);
    c.geodesic_weight = t.get_number("geodesic_weight", c.geodesic_weight, kLossWeight);
    c.threads = t.get_int("threads", c.threads, 1, kMaxThreads);
    c.early_stop_patience = t.get_int("early_stop_patience", c.early_stop_patience, 0, kMaxEpochs);
    c.ema_decay = t.get_number("ema_decay", c.ema_decay, Range::closed_open(0, 1));
    {
      JsonReader a = t.child("augment");
      c.augment.noise = a.get_number("noise", c.augment.noise, Range::closed(0, 0.5));
      c.augment.gain = a.get_number("gain", c.augment.gain, Range::closed(0, 0.5));
      c.augment.offset = a.get_number("offset", c.augment.offset, Range::closed(0, 0.5));
      a.finish();
    }
    t.finish();
    const auto name = c.encoding.find("name");
    const std::string enc = name == c.encoding.end() ? "euler-sincos"
                            : name->is_string()      ? name->get<std::string>()
                                                     : json_excerpt(*name);
    if (c.schedule != Schedule::kCosine && c.warmup_epochs != kDefaults.warmup_epochs) {
      t.fail("warmup_epochs", ignored(std::to_string(c.warmup_epochs), "training.schedule is \"plateau\" (the warm-up "
                                      "belongs to the cosine schedule)", "set training.schedule to \"cosine\""));
    }
    if (c.schedule == Schedule::kCosine) {
      const PlateauOptions& p = c.plateau;
      const PlateauOptions& q = kDefaults.plateau;
      const std::pair<const char*, double> set[] = {
          {"patience", p.patience != q.patience ? p.patience : kNaN},
          {"factor", p.factor != q.factor ? p.factor : kNaN},
          {"min_lr", p.min_lr != q.min_lr ? p.min_lr : kNaN},
          {"threshold", p.threshold != q.threshold ? p.threshold : kNaN}};
      for (const auto& [key, value] : set) {
        if (std::isnan(value)) continue;
        t.fail(std::string("plateau.") + key,
               ignored(format_number(value), "training.schedule is \"cosine\" (the plateau options belong to the "
                                             "plateau schedule)",
                       "set training.schedule to \"plateau\""));
      }
    }
    if (c.sin_weight != kDefaults.sin_weight && (c.loss != LossKind::kWeightedMse || enc != "euler-sincos")) {
      t.fail("sin_weight", ignored(format_number(c.sin_weight),
                                   c.loss != LossKind::kWeightedMse
                                       ? std::string("training.loss is \"") + enum_name(c.loss, kLossNames) + "\""
                                       : "the encoding " + quote_excerpt(enc, '"') + " has no .sin columns",
                                   "use training.loss \"weighted_mse\" with encoding \"euler-sincos\" (it weights "
                                   "that encoding's .sin columns)"));
    }
    if (c.geodesic_weight != kDefaults.geodesic_weight && c.loss != LossKind::kMseGeodesic) {
      t.fail("geodesic_weight", ignored(format_number(c.geodesic_weight),
                                        std::string("training.loss is \"") + enum_name(c.loss, kLossNames) + "\"",
                                        "set training.loss to \"mse+geodesic\""));
    }
    if (loss_uses_geodesic(c.loss) && !encoding_has_geodesic_loss(enc)) {
      // No differentiable Euler -> rotation path: docs/rotations.md says why.
      t.fail("loss", std::string("\"") + enum_name(c.loss, kLossNames) + "\" needs a rotation-valued encoding (encoding.name \"rot6d\" or \"quat\"), "
             "but encoding.name is " + quote_excerpt(enc, '"'));
    }
  }
  {
    JsonReader s = r.child("synergy");
    c.synergy = SynergyConfig::from_reader(s);
    if (c.synergy.mode == SynergyMode::kPcaOutput && c.loss != LossKind::kMse && c.loss != LossKind::kWeightedMse) {
      s.fail("mode", std::string("\"pca-output\" trains the predicted components with MSE; training.loss \"") +
                         enum_name(c.loss, kLossNames) + "\" does not apply (use mse or weighted_mse)");
    }
  }
  r.finish();
  return c;
}

TrainConfig TrainConfig::from_file(const std::string& path) {
  return from_json(parse_json(read_file(path, kConfigReadLimit), path), path);
}

nlohmann::json TrainConfig::to_json() const {
  return {{"model", model},
          {"encoding", encoding},
          {"data",
           {{"context", context},
            {"filter", filter},
            {"zscore_threshold", zscore_threshold},
            {"filter_test", enum_name(filter_test, kFilterTestNames)},
            {"input_tolerance", input_tolerance}}},
          {"split",
           {{"mode", enum_name(split, kConfigSplitNames)},
            {"test_fraction", test_fraction},
            {"validation_fraction", validation_fraction},
            {"seed", split_seed},
            {"selection", enum_name(selection, kSelectionNames)},
            {"statistics", enum_name(statistics, kStatisticsNames)}}},
          {"training",
           {{"epochs", epochs},
            {"batch_size", batch_size},
            {"lr", adam.lr},
            {"weight_decay", adam.weight_decay},
            {"beta1", adam.beta1},
            {"beta2", adam.beta2},
            {"adam_eps", adam.eps},
            {"plateau",
             {{"patience", plateau.patience},
              {"factor", plateau.factor},
              {"min_lr", plateau.min_lr},
              {"threshold", plateau.threshold}}},
            {"schedule", enum_name(schedule, kScheduleNames)},
            {"warmup_epochs", warmup_epochs},
            {"seed", seed},
            {"loss", enum_name(loss, kLossNames)},
            {"sin_weight", sin_weight},
            {"geodesic_weight", geodesic_weight},
            {"threads", threads},
            {"early_stop_patience", early_stop_patience},
            {"ema_decay", ema_decay},
            {"augment", {{"noise", augment.noise}, {"gain", augment.gain}, {"offset", augment.offset}}}}},
          {"synergy", synergy.to_json()}};
}

}  // namespace handretarget
