// Training configs: every numeric option has a range (docs/reliability.md), integers are never
// truncated, and the error names the key and the accepted range.
#include <catch2/catch.hpp>

#ifndef _WIN32
#include <unistd.h>
#endif

#include <algorithm>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <thread>

#include "handretarget/core/errors.h"
#include "handretarget/train/config.h"

using namespace handretarget;
using Json = nlohmann::json;

namespace {

// {"<section>": {"<key>": value}}, or {"training": {"plateau": {...}}} for plateau keys.
Json with(const std::string& section, const std::string& key, const Json& value) {
  if (section == "training.plateau") return {{"training", {{"plateau", {{key, value}}}}}};
  if (section == "synergy.autoencoder") return {{"synergy", {{"mode", "ae-latent"}, {"latent", 4}, {"autoencoder", {{key, value}}}}}};
  return {{section, {{key, value}}}};
}

std::string error_of(const Json& j) {
  try {
    TrainConfig::from_json(j, "c.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST_CASE("config: out-of-range training values are refused with the key and the range", "[train][config]") {
  // Unchecked, each would start 31,900 threads, wrap, truncate, or fail much later with a
  // misleading message.
  CHECK_THAT(error_of(with("training", "threads", 100000)),
             Catch::Equals("c.json.training.threads: expected an integer in 1..256, got 100000"));
  CHECK_THAT(error_of(with("training", "epochs", 3e9)),
             Catch::Contains("c.json.training.epochs: expected an integer in 1..1000000"));
  CHECK_THAT(error_of(with("training", "epochs", 2.5)),
             Catch::Equals("c.json.training.epochs: expected an integer in 1..1000000, got 2.5"));
  CHECK_THAT(error_of(with("training", "beta1", 1)),
             Catch::Equals("c.json.training.beta1: expected a number in [0, 1), got 1"));
  CHECK_THAT(error_of(with("training", "adam_eps", -1e-8)), Catch::Contains("training.adam_eps") && Catch::Contains("(0, 1]"));
  CHECK_THAT(error_of(with("training", "sin_weight", -2)), Catch::Contains("training.sin_weight") && Catch::Contains("[0, 1000]"));
  CHECK_THAT(error_of(with("training.plateau", "min_lr", -1e-6)), Catch::Contains("training.plateau.min_lr") && Catch::Contains("[0, 1]"));
  CHECK_THAT(error_of(with("training.plateau", "threshold", -0.1)),
             Catch::Contains("training.plateau.threshold") && Catch::Contains("[0, 1)"));
}

TEST_CASE("config: every numeric key rejects a value outside its range and a wrong type", "[train][config]") {
  struct Case {
    const char* section;
    const char* key;
    Json bad;
  };
  const Case cases[] = {
      {"data", "context", 0},              {"data", "context", 257},           {"data", "context", 1.5},
      {"data", "zscore_threshold", 0},     {"data", "zscore_threshold", 101},  {"data", "input_tolerance", 0.5},
      {"data", "input_tolerance", -0.1},   {"split", "test_fraction", 0},      {"split", "test_fraction", 1},
      {"split", "validation_fraction", 1}, {"split", "seed", -1},              {"split", "seed", 0.5},
      {"training", "epochs", 0},           {"training", "epochs", 1000001},    {"training", "batch_size", 1},
      {"training", "batch_size", 1 << 21}, {"training", "lr", 0},              {"training", "lr", 2},
      {"training", "weight_decay", -1e-9}, {"training", "weight_decay", 1.5},  {"training", "beta2", 1},
      {"training", "beta2", -0.1},         {"training", "beta1", -0.1},        {"training", "adam_eps", 0},
      {"training", "seed", -3},            {"training", "geodesic_weight", -1}, {"training", "sin_weight", 1e4},
      {"training", "threads", 0},          {"training", "threads", 4.0000001}, {"training.plateau", "patience", -1},
      {"training.plateau", "patience", 2.5}, {"training.plateau", "factor", 1}, {"training.plateau", "factor", 0},
      {"training.plateau", "min_lr", 2},   {"training.plateau", "threshold", 1},
      {"synergy", "components", -1},       {"synergy", "components", 2.5},     {"synergy", "components_of", 10001},
      {"synergy", "variance", 1.5},        {"synergy", "latent", -2},          {"synergy", "latent_of", 0.5},
      {"synergy", "alpha", -1},            {"synergy", "beta", 1001},          {"synergy", "gamma", -0.5},
      {"synergy.autoencoder", "hidden", Json::array({0})},
      {"synergy.autoencoder", "hidden", Json::array({100000000})},
      {"synergy.autoencoder", "epochs", 0}, {"synergy.autoencoder", "batch_size", 1},
      {"synergy.autoencoder", "lr", 0},    {"synergy.autoencoder", "weight_decay", -1},
      {"synergy.autoencoder", "seed", -1},
  };
  for (const Case& c : cases) {
    const std::string full = std::string(c.section) + "." + c.key;
    INFO(full << " = " << c.bad.dump());
    CHECK_THAT(error_of(with(c.section, c.key, c.bad)), Catch::Contains("c.json." + full + ": expected"));
    CHECK_THAT(error_of(with(c.section, c.key, "text")), Catch::Contains("c.json." + full + ": expected"));
  }
}

TEST_CASE("config: the edges of each range are accepted", "[train][config]") {
  const TrainConfig c = TrainConfig::from_json(
      {{"data", {{"context", 256}, {"zscore_threshold", 100}, {"input_tolerance", 0}}},
       {"split", {{"test_fraction", 0.999}, {"validation_fraction", 0.5}, {"seed", 18446744073709551615ull}}},
       {"training",
        {{"epochs", 1e6},
         {"batch_size", 2},
         {"lr", 1},
         {"weight_decay", 1},
         {"beta1", 0},
         {"beta2", 0.9999},
         {"adam_eps", 1},
         {"threads", 256},
         {"sin_weight", 0},
         {"plateau", {{"patience", 0}, {"min_lr", 1}, {"threshold", 0}}}}}},
      "edges");
  // geodesic_weight only applies to loss mse+geodesic (a rotation encoding).
  CHECK(TrainConfig::from_json({{"encoding", {{"name", "rot6d"}}},
                                {"training", {{"loss", "mse+geodesic"}, {"geodesic_weight", 1000}}}},
                               "edges")
            .geodesic_weight == 1000);
  CHECK(c.epochs == 1000000);
  CHECK(c.context == 256);
  CHECK(c.threads == 256);
  CHECK(c.split_seed == 18446744073709551615ull);
  CHECK(c.adam.beta1 == 0.0f);
}

TEST_CASE("config: docs/reliability.md's range table lists every option of TrainConfig", "[train][config]") {
  std::ifstream in(std::filesystem::path(HANDRETARGET_SOURCE_DIR) / "docs/reliability.md");
  REQUIRE(in);
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  // Every leaf key of the resolved config, as "section.key" (the table's first column).
  std::vector<std::string> missing;
  const Json j = TrainConfig{}.to_json();
  // "model" and "encoding" are handed to make_model / make_encoding; the table lists their keys.
  std::function<void(const Json&, const std::string&)> walk = [&](const Json& v, const std::string& path) {
    if (path == "model" || path == "encoding") return;
    if (v.is_object()) {
      for (auto it = v.begin(); it != v.end(); ++it) walk(it.value(), path.empty() ? it.key() : path + "." + it.key());
      return;
    }
    if (doc.find("`" + path + "`") == std::string::npos) missing.push_back(path);
  };
  walk(j, "");
  CAPTURE(missing);
  CHECK(missing.empty());
}

TEST_CASE("training.threads defaults to the hardware's threads, capped", "[train][config]") {
  const unsigned hw = std::thread::hardware_concurrency();
  const int want = hw == 0 ? 1 : std::min(static_cast<int>(hw), kDefaultTrainingThreadsCap);
  CHECK(TrainConfig{}.threads == want);
  CHECK(TrainConfig::from_json(nlohmann::json::object(), "c.json").threads == want);
  CHECK(TrainConfig::from_json({{"training", {{"threads", 1}}}}, "c.json").threads == 1);
}

#ifndef _WIN32  // /dev/zero is POSIX

TEST_CASE("config: /dev/zero or a config over 1 MiB is refused as it is read, naming the limit", "[train][config]") {
  CHECK_THROWS_AS(TrainConfig::from_file("/dev/zero"), IoError);
  CHECK_THROWS_WITH(TrainConfig::from_file("/dev/zero"),
                    "/dev/zero: more than 1 MiB (1048576 bytes), the limit for a config file");
  const std::string path = (std::filesystem::temp_directory_path() / ("hr-big-config-" + std::to_string(::getpid()) + ".json")).string();
  {
    std::ofstream(path) << "{\"seed\": 1" << std::string((1 << 20), ' ') << "}";
  }
  CHECK_THROWS_WITH(TrainConfig::from_file(path), path + ": more than 1 MiB (1048576 bytes), the limit for a config file");
  std::filesystem::remove(path);
}

#endif

TEST_CASE("config: a key that only matters in another mode is refused, naming the key and why", "[train][config]") {
  struct Case {
    Json config;
    const char* key;   // the full key path the message must name
    const char* mode;  // the setting that makes it do nothing
  };
  const Case cases[] = {
      {{{"training", {{"warmup_epochs", 5}}}}, "training.warmup_epochs", "training.schedule is \"plateau\""},
      {{{"training", {{"schedule", "plateau"}, {"warmup_epochs", 1}}}}, "training.warmup_epochs", "schedule"},
      {{{"training", {{"schedule", "cosine"}, {"plateau", {{"patience", 3}}}}}}, "training.plateau.patience",
       "training.schedule is \"cosine\""},
      {{{"training", {{"schedule", "cosine"}, {"plateau", {{"factor", 0.25}}}}}}, "training.plateau.factor", "cosine"},
      {{{"training", {{"schedule", "cosine"}, {"plateau", {{"min_lr", 1e-6}}}}}}, "training.plateau.min_lr", "cosine"},
      {{{"training", {{"schedule", "cosine"}, {"plateau", {{"threshold", 0.01}}}}}}, "training.plateau.threshold",
       "cosine"},
      {{{"data", {{"filter", false}, {"zscore_threshold", 3}}}}, "data.zscore_threshold", "data.filter is false"},
      {{{"data", {{"filter", false}, {"filter_test", "always"}}}}, "data.filter_test", "data.filter is false"},
      {{{"split", {{"statistics", "all"}}}, {"data", {{"filter_test", "never"}}}}, "data.filter_test",
       "split.statistics is \"all\""},
      {{{"split", {{"selection", "test"}, {"validation_fraction", 0.3}}}}, "split.validation_fraction",
       "split.selection is \"test\""},
      {{{"protocol", "published"}, {"split", {{"validation_fraction", 0.3}}}}, "split.validation_fraction",
       "selection is \"test\""},
      {{{"split", {{"mode", "time"}, {"seed", 7}}}}, "split.seed", "split.mode is \"time\""},
      {{{"training", {{"loss", "mse"}, {"sin_weight", 3}}}}, "training.sin_weight", "training.loss is \"mse\""},
      {{{"encoding", {{"name", "euler-raw"}}}, {"training", {{"sin_weight", 3}}}}, "training.sin_weight",
       "has no .sin columns"},
      {{{"training", {{"geodesic_weight", 2}}}}, "training.geodesic_weight", "training.loss is \"weighted_mse\""},
      {{{"encoding", {{"name", "rot6d"}}}, {"training", {{"loss", "geodesic"}, {"geodesic_weight", 2}}}},
       "training.geodesic_weight", "training.loss is \"geodesic\""},
  };
  for (const Case& c : cases) {
    INFO(c.config.dump());
    const std::string e = error_of(c.config);
    CHECK_THAT(e, Catch::Contains(std::string("c.json.") + c.key + ": is set (to "));
    CHECK_THAT(e, Catch::Contains(std::string("does nothing because ")) && Catch::Contains(c.mode));
  }
  // Each applies where its mode is on, and a key at its default is accepted anywhere.
  CHECK(error_of({{"training", {{"schedule", "cosine"}, {"warmup_epochs", 5}}}}) == "(accepted)");
  CHECK(error_of({{"training", {{"plateau", {{"patience", 3}}}, {"warmup_epochs", 0}}}}) == "(accepted)");
  CHECK(error_of({{"data", {{"filter", false}, {"zscore_threshold", 2.5}, {"filter_test", "auto"}}}}) == "(accepted)");
  CHECK(error_of({{"split", {{"mode", "random"}, {"seed", 7}}}}) == "(accepted)");
  CHECK(error_of({{"split", {{"selection", "test"}, {"validation_fraction", 0}}}}) == "(accepted)");
  CHECK(error_of({{"training", {{"sin_weight", 3}}}}) == "(accepted)");
}

TEST_CASE("config: what to_json writes reads back in every mode (model headers keep it)", "[train][config]") {
  const Json modes[] = {
      Json::object(),
      {{"training", {{"schedule", "cosine"}, {"warmup_epochs", 5}}}},
      {{"data", {{"filter", false}}}},
      {{"protocol", "published"}},
      {{"split", {{"mode", "time"}, {"selection", "test"}, {"validation_fraction", 0}}}},
      {{"encoding", {{"name", "rot6d"}}}, {"training", {{"loss", "mse+geodesic"}, {"geodesic_weight", 3}}}},
  };
  for (const Json& m : modes) {
    INFO(m.dump());
    const TrainConfig c = TrainConfig::from_json(m, "c.json");
    CHECK(TrainConfig::from_json(c.to_json(), "header").to_json() == c.to_json());
  }
}

TEST_CASE("config files: a key given twice is refused with its line and column, at any depth", "[train][config]") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "handretarget-config-dup";
  std::filesystem::create_directories(dir);
  const auto error_of_file = [&](const std::string& text) {
    const std::string path = (dir / "c.json").string();
    std::ofstream(path, std::ios::binary) << text;
    try {
      TrainConfig::from_file(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  CHECK_THAT(error_of_file("{\"training\": {\"loss\": \"bogus\",\n \"loss\": \"mse\"}}"),
             Catch::Contains("c.json: duplicate key 'loss' at line 2, column 2 (byte 32); the first is at line 1, "
                             "column 15 (byte 14)"));
  CHECK_THAT(error_of_file("{\"epochs\": 1, \"data\": {}, \"data\": {}}"), Catch::Contains("duplicate key 'data'"));
  // The same key in two different objects is no duplicate; an escaped spelling of a key is one.
  CHECK(error_of_file("{\"data\": {\"context\": 1}, \"training\": {\"epochs\": 2}, \"synergy\": {}}") ==
        "(accepted)");
  CHECK_THAT(error_of_file("{\"data\": {\"context\": 1, \"con\\u0074ext\": 2}}"), Catch::Contains("duplicate key 'context'"));
  CHECK_THAT(error_of_file("{\"data\": {\"context\": 1,}}"), Catch::Contains("c.json: not valid JSON at line 1, column"));
  std::filesystem::remove_all(dir);
}
