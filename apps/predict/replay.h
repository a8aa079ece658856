// handretarget-predict replay: plays a glove log to a running server over protocol v2, as a
// Unity client would, at the log's timestamps (20 Hz without a TimeStamp column), writes the
// replies, prints latency and timing-error percentiles, and with --check compares the replies
// with `csv` on the same log (docs/wire-protocol.md, "Replay").
#pragma once

#include <functional>
#include <string>

#include "common/cli.h"
#include "handretarget/serve/predictor.h"

namespace handretarget::app {

struct ReplayArgs {
  std::string in, out, host = "127.0.0.1", model, side = "unspecified";
  int port = 65432;
  double speed = 1.0;
  bool check = false;
  bool allow_incomplete = false;
  double timeout_s = 10.0;  // for each reply
  PoseFilterOptions filters;
};

void define_replay(CLI::App& cmd, ReplayArgs& a);
// load: the predictor of --model (only with --check). Exit status 0, or 1 if --check finds a
// reply that differs from csv.
int run_replay(const ReplayArgs& a, const std::function<Predictor(const std::string& path)>& load);

}  // namespace handretarget::app
