#include "handretarget/train/config.h"

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/atomic_file.h"
#include "handretarget/train/losses.h"

namespace handretarget {

TrainConfig TrainConfig::from_json(const nlohmann::json& j, const std::string& source) {
  TrainConfig c;
  JsonReader r(j, source);
  r.get<std::string>("description", "");
  const std::string protocol = r.get_choice("protocol", "clean", {"clean", "published"});
  if (protocol == "published") {
    c.selection = "test";
    c.statistics = "all";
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
    c.context = d.get<int>("context", c.context);
    c.filter = d.get<bool>("filter", c.filter);
    c.zscore_threshold = d.get<double>("zscore_threshold", c.zscore_threshold);
    c.filter_test = d.get_choice("filter_test", c.filter_test, {"auto", "always", "never"});
    c.input_tolerance = d.get<double>("input_tolerance", c.input_tolerance);
    d.finish();
    if (c.context < 1 || c.context > 256) d.fail("context", "must be in 1..256");
    if (!(c.zscore_threshold > 0)) d.fail("zscore_threshold", "must be positive");
    if (!(c.input_tolerance >= 0 && c.input_tolerance < 0.5)) d.fail("input_tolerance", "must be in [0, 0.5)");
  }
  {
    JsonReader s = r.child("split");
    c.split = s.get_choice("mode", c.split, {"random", "time"});
    c.test_fraction = s.get<double>("test_fraction", c.test_fraction);
    c.validation_fraction = s.get<double>("validation_fraction", c.validation_fraction);
    c.split_seed = s.get<std::uint64_t>("seed", c.split_seed);
    c.selection = s.get_choice("selection", c.selection, {"validation", "test"});
    c.statistics = s.get_choice("statistics", c.statistics, {"train", "all"});
    s.finish();
    if (!(c.test_fraction > 0 && c.test_fraction < 1)) s.fail("test_fraction", "must be in (0, 1)");
    if (!(c.validation_fraction >= 0 && c.validation_fraction < 1)) {
      s.fail("validation_fraction", "must be in [0, 1)");
    }
    if (c.selection == "validation" && c.validation_fraction == 0) {
      s.fail("validation_fraction", "must be > 0 when selection is \"validation\"");
    }
  }
  {
    JsonReader t = r.child("training");
    c.epochs = t.get<int>("epochs", c.epochs);
    c.batch_size = t.get<int>("batch_size", c.batch_size);
    c.adam.lr = t.get<float>("lr", c.adam.lr);
    c.adam.weight_decay = t.get<float>("weight_decay", c.adam.weight_decay);
    c.adam.beta1 = t.get<float>("beta1", c.adam.beta1);
    c.adam.beta2 = t.get<float>("beta2", c.adam.beta2);
    c.adam.eps = t.get<float>("adam_eps", c.adam.eps);
    {
      JsonReader p = t.child("plateau");
      c.plateau.patience = p.get<int>("patience", c.plateau.patience);
      c.plateau.factor = p.get<float>("factor", c.plateau.factor);
      c.plateau.min_lr = p.get<float>("min_lr", c.plateau.min_lr);
      c.plateau.threshold = p.get<float>("threshold", c.plateau.threshold);
      p.finish();
      if (c.plateau.patience < 0) p.fail("patience", "must be >= 0");
      if (!(c.plateau.factor > 0 && c.plateau.factor < 1)) p.fail("factor", "must be in (0, 1)");
    }
    c.seed = t.get<std::uint64_t>("seed", c.seed);
    c.loss = t.get_choice("loss", c.loss, {"weighted_mse", "mse", "geodesic", "mse+geodesic"});
    c.sin_weight = t.get<double>("sin_weight", c.sin_weight);
    c.geodesic_weight = t.get<double>("geodesic_weight", c.geodesic_weight);
    c.threads = t.get<int>("threads", c.threads);
    t.finish();
    if (c.epochs < 1) t.fail("epochs", "must be >= 1");
    if (c.batch_size < 2) t.fail("batch_size", "must be >= 2 (BatchNorm needs two rows)");
    if (!(c.adam.lr > 0)) t.fail("lr", "must be positive");
    if (c.adam.weight_decay < 0) t.fail("weight_decay", "must be >= 0");
    if (c.threads < 1) t.fail("threads", "must be >= 1");
    if (!(c.geodesic_weight >= 0)) t.fail("geodesic_weight", "must be >= 0");
    const auto name = c.encoding.find("name");
    const std::string enc = name == c.encoding.end() ? "euler-sincos"
                            : name->is_string()      ? name->get<std::string>()
                                                     : name->dump();
    if (loss_uses_geodesic(c.loss) && !encoding_has_geodesic_loss(enc)) {
      // No differentiable Euler -> rotation path: docs/rotations.md says why.
      t.fail("loss", "\"" + c.loss + "\" needs a rotation-valued encoding (encoding.name \"rot6d\" or \"quat\"), "
             "but encoding.name is \"" + enc + "\"");
    }
  }
  {
    JsonReader s = r.child("synergy");
    c.synergy = SynergyConfig::from_reader(s);
    if (c.synergy.mode == "pca-output" && c.loss != "mse" && c.loss != "weighted_mse") {
      s.fail("mode", "\"pca-output\" trains the predicted components with MSE; training.loss \"" + c.loss +
             "\" does not apply (use mse or weighted_mse)");
    }
  }
  r.finish();
  return c;
}

TrainConfig TrainConfig::from_file(const std::string& path) {
  const std::string text = read_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError(path + ": not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
    throw ConfigError(path + ": not usable JSON: " + e.what());
  }
  return from_json(j, path);
}

nlohmann::json TrainConfig::to_json() const {
  return {{"model", model},
          {"encoding", encoding},
          {"data",
           {{"context", context},
            {"filter", filter},
            {"zscore_threshold", zscore_threshold},
            {"filter_test", filter_test},
            {"input_tolerance", input_tolerance}}},
          {"split",
           {{"mode", split},
            {"test_fraction", test_fraction},
            {"validation_fraction", validation_fraction},
            {"seed", split_seed},
            {"selection", selection},
            {"statistics", statistics}}},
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
            {"seed", seed},
            {"loss", loss},
            {"sin_weight", sin_weight},
            {"geodesic_weight", geodesic_weight},
            {"threads", threads}}},
          {"synergy", synergy.to_json()}};
}

}  // namespace handretarget
