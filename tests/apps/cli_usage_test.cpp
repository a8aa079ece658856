// The apps' command lines (CLI11): every subcommand answers --help from the same definitions
// that parse it; usage errors name the option and the accepted range, on one line, exit 2.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "apps/run_app.h"

using namespace handretarget::test;

namespace {
struct HelpCase {
  const std::string* bin;
  std::vector<std::string> args;
  std::vector<std::string> expected;  // in the help text
};
}  // namespace

TEST_CASE("every subcommand's --help prints its usage and options, exit 0", "[apps][cli]") {
  const std::vector<HelpCase> cases = {
      {&train_bin(), {"--help"}, {"Subcommands:", "eval", "synth", "suite", "--data", "--out", "MODEL.partial"}},
      {&train_bin(), {"train", "--help"}, {"Usage: handretarget-train train", "--config", "--epochs", "1..1000000"}},
      {&train_bin(),
       {"eval", "--help"},
       {"Usage: handretarget-train eval", "--model", "--filter", "--missing-abduction"}},
      {&train_bin(), {"synth", "--help"}, {"Usage: handretarget-train synth", "--fingers", "--rows", "--seed"}},
      {&train_bin(), {"suite", "--help"}, {"Usage: handretarget-train suite", "--configs", "--no-train", "--report"}},
      {&train_bin(), {"--data", "x.csv", "--help"}, {"Usage: handretarget-train train", "--test-data"}},
      {&predict_bin(), {"--help"}, {"Subcommands:", "serve", "csv", "info"}},
      {&predict_bin(),
       {"serve", "--help"},
       {"Usage: handretarget-predict serve", "--busy-poll", "--allow-incomplete", "0..65535"}},
      {&predict_bin(), {"csv", "--help"}, {"Usage: handretarget-predict csv", "--in", "--out", "--allow-incomplete"}},
      {&predict_bin(), {"info", "--help"}, {"Usage: handretarget-predict info", "--model"}},
      {&predict_bin(),
       {"retarget", "--help"},
       {"Usage: handretarget-predict retarget", "--rig", "--side", "--local", "webxr-generic-hand", "POSES.csv"}},
      {&predict_bin(), {"rig", "--help"}, {"Usage: handretarget-predict rig", "--from", "--standard", "--name"}},
  };
  for (const auto& c : cases) {
    const AppResult r = run_app(*c.bin, c.args, 20.0);
    INFO(*c.bin << " " << c.args.front() << " ...\n" << r.out << r.err);
    CHECK(r.code == 0);
    CHECK(r.err.empty());
    for (const auto& e : c.expected) CHECK_THAT(r.out, Catch::Contains(e));
  }
  // No arguments: the overview, as a usage error.
  const AppResult none = run_app(train_bin(), {}, 20.0);
  CHECK(none.code == 2);
  CHECK_THAT(none.out, Catch::Contains("Subcommands:"));
}

TEST_CASE("usage errors name the option and the accepted range, one line, exit 2", "[apps][cli]") {
  struct Case {
    const std::string* bin;
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {&train_bin(),
       {"--data", "x.csv", "--out", "m.hrm", "--epochs", "2.5"},
       "error: --epochs: '2.5' is not an integer; expected an integer in 1..1000000"},
      {&train_bin(),
       {"--data", "x.csv", "--out", "m.hrm", "--epochs", "3e9"},
       "error: --epochs: '3e9' is not an integer"},
      {&train_bin(), {"--data", "x.csv", "--out", "m.hrm", "--epochs", "0"}, "error: --epochs: 0 is not in 1..1000000"},
      {&train_bin(),
       {"--data", "x.csv", "--out", "m.hrm", "--context", "300"},
       "error: --context: 300 is not in 1..256"},
      {&train_bin(), {"--data", "x.csv", "--out", "m.hrm", "--seed", "-1"}, "error: --seed: '-1' is not an integer"},
      {&train_bin(),
       {"--data", "x.csv", "--out", "m.hrm", "--missing-abduction", "nan"},
       "error: --missing-abduction: nan is not finite; expected a number in 0..1"},
      {&train_bin(), {"--data", "x.csv", "--out", "m.hrm", "--bogus"}, "--bogus"},
      {&train_bin(), {"--data", "x.csv"}, "error: --out is required"},
      {&train_bin(),
       {"eval", "--model", "m.hrm", "--data", "x.csv", "--filter", "-1"},
       "error: --filter: -1 is not in 0..1e+06"},
      {&train_bin(), {"synth", "--fingers", "4", "--out", "s.csv"}, "error: --fingers: 4 not in {3,5}"},
      {&train_bin(), {"synth", "--rows", "0", "--out", "s.csv"}, "error: --rows: 0 is not in 1..10000000"},
      {&train_bin(),
       {"suite", "--configs", "c", "--data", "x.csv", "--out", "o", "--ae-epochs", "x"},
       "error: --ae-epochs: 'x' is not an integer"},
      {&train_bin(), {"nonsense"}, "error: unknown command 'nonsense'; expected train, eval, finetune, plot, synth or suite"},
      {&predict_bin(), {"serve", "--model", "m.hrm", "--port", "70000"}, "error: --port: 70000 is not in 0..65535"},
      {&predict_bin(),
       {"serve", "--model", "m.hrm", "--max-clients", "2000000000"},
       "error: --max-clients: 2000000000 is not in 1..10000"},
      {&predict_bin(), {"serve", "--model", "m.hrm", "--port", "010x"}, "error: --port: '010x' is not an integer"},
      {&predict_bin(), {"csv", "--model", "m.hrm", "--in", "x.csv"}, "error: --out is required"},
      {&predict_bin(), {"info"}, "error: --model is required"},
      {&predict_bin(), {"nonsense"}, "error: unknown command 'nonsense'; expected serve, csv, info, upgrade, export, replay, view, retarget or rig"},
      // Smoothing: the option and every range named.
      {&predict_bin(), {"csv", "--model", "m.hrm", "--in", "x.csv", "--out", "y.csv", "--smooth", "0,0.3"},
       "error: --smooth: MIN_CUTOFF 0, BETA 0.3, D_CUTOFF 1: out of range; expected MIN_CUTOFF in 0.001..1000 Hz, "
       "BETA in 0..1000 (Hz per rad/s), D_CUTOFF in 0.001..1000 Hz"},
      {&predict_bin(), {"serve", "--model", "m.hrm", "--smooth", "1,-1"}, "error: --smooth: MIN_CUTOFF 1, BETA -1"},
      {&predict_bin(), {"serve", "--model", "m.hrm", "--smooth", "1"},
       "error: --smooth: '1' is not MIN_CUTOFF,BETA[,D_CUTOFF]"},
      {&predict_bin(), {"csv", "--model", "m.hrm", "--in", "x.csv", "--out", "y.csv", "--smooth", "nan,1"},
       "error: --smooth: MIN_CUTOFF nan, BETA 1, D_CUTOFF 1: out of range"},
      {&train_bin(), {"finetune", "--model", "m.hrm", "--data", "x.csv", "--out", "t.hrm", "--freeze", "body"},
       "error: --freeze: body not in {none,heads-only}"},
      {&train_bin(), {"finetune", "--model", "m.hrm", "--data", "x.csv", "--out", "t.hrm", "--lr", "2"},
       "error: --lr: 2 is not in 1e-08..1"},
  };
  for (const auto& c : cases) {
    const AppResult r = run_app(*c.bin, c.args, 20.0);
    INFO(c.args.front() << " ...\nstdout: " << r.out << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK_THAT(r.err, Catch::Contains("--help"));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }
}

TEST_CASE("an option's value in a leading-zero spelling is decimal, not octal", "[apps][cli]") {
  // CLI11 alone reads "010" as 8: the range validator rewrites it to 10 first.
  const std::string out =
      (std::filesystem::temp_directory_path() / ("handretarget-octal-" + std::to_string(::getpid()) + ".csv")).string();
  const AppResult r = run_app(train_bin(), {"synth", "--rows", "010", "--fingers", "3", "--out", out}, 20.0);
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Catch::StartsWith("wrote 10 rows"));
  std::filesystem::remove(out);
}
