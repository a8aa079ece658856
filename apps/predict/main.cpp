// handretarget-predict: serve a trained model over TCP, predict a CSV file, or describe a model.
// Thin: parses flags, calls the library (and server.h for the socket loop). Errors end in one
// line on stderr and a non-zero exit.
#include <cstdio>
#include <string>

#include "common/cli.h"
#include "common/utf8_args.h"
#include "handretarget/core/errors.h"
#include "handretarget/data/csv.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "server.h"

namespace hr = handretarget;

namespace {

constexpr const char* kUsage = R"(handretarget-predict: glove inputs -> hand joint angles with a trained model

usage:
  handretarget-predict serve --model FILE [--host 127.0.0.1] [--port 65432] [--max-clients 64]
                       [--idle-timeout S] [--frame-timeout S] [--send-timeout S] [--drain-timeout S]
                       [--busy-poll US] [--allow-remote]
      Serve the glove protocol (docs/wire-protocol.md): 16-byte requests of 4 little-endian
      float32, replies of n_angles little-endian float32 degrees. --port 0 picks a free port;
      the ready line names it. Binding a non-loopback --host needs --allow-remote (there is no
      authentication). --max-clients at most 10000; when all are taken a newcomer replaces the
      connection longest without a complete request (none within 1 s). Timeouts in seconds,
      0..86400, 0 = never: --idle-timeout (no complete request, default 30), --frame-timeout (a
      frame begun and not finished, default 2), --send-timeout (replies not read, default 10);
      --drain-timeout (default 5). --busy-poll: after the last request keep polling this many
      microseconds (0..1000000, default 50; 0 = always sleep): a client in a tight loop is
      answered without a thread wake-up. SIGINT/SIGTERM/SIGHUP drain and exit 0.
  handretarget-predict csv --model FILE --in glove.csv --out angles.csv
      Predict every row (in file order, as one stream) and write the Unity logger's format:
      TimeStamp (if the input has it), the layout's angle columns, the 4 inputs.
  handretarget-predict info --model FILE
      Layout, encoding, architecture, parameter count and training figures.
)";

int run_serve(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 2,
                  {"model", "host", "port", "max-clients", "idle-timeout", "frame-timeout", "send-timeout", "drain-timeout",
                   "busy-poll"}, {},
                  {"allow-remote"});
  hr::app::ServerOptions o;
  o.host = a.get("host", o.host);
  const int port = a.number<int>("port", o.port);
  if (port < 0 || port > 65535) throw hr::cli::UsageError("--port must be in 0..65535");
  o.port = static_cast<unsigned short>(port);
  o.max_clients = a.number<int>("max-clients", o.max_clients);
  o.idle_timeout_s = a.number<double>("idle-timeout", o.idle_timeout_s);
  o.frame_timeout_s = a.number<double>("frame-timeout", o.frame_timeout_s);
  o.send_timeout_s = a.number<double>("send-timeout", o.send_timeout_s);
  o.drain_timeout_s = a.number<double>("drain-timeout", o.drain_timeout_s);
  o.busy_poll_us = a.number<double>("busy-poll", o.busy_poll_us);
  try {
    hr::app::validate(o);  // the ranges live beside the server that depends on them
  } catch (const std::invalid_argument& e) {
    throw hr::cli::UsageError(e.what());
  }
  o.allow_remote = a.has("allow-remote");
  // Load before binding: a bad model file must fail start-up, not the first request.
  const hr::Predictor predictor = hr::Predictor::from_file(a.require("model"));
  const hr::app::ServerStats s = hr::app::run_server(predictor, o, [&](const std::string& address) {
    std::printf("handretarget-predict: listening on %s; %s; %zu-byte replies; max-clients %d, idle-timeout %g s\n",
                address.c_str(), predictor.summary().c_str(), hr::reply_bytes(predictor.n_angles()),
                o.max_clients, o.idle_timeout_s);
    std::fflush(stdout);
  });
  std::printf("handretarget-predict: stopped; %llu requests, %llu connections (%llu refused over max-clients, "
              "%llu replaced by a newcomer, %llu refused out of descriptors, %llu idle, %llu stalled mid-frame, "
              "%llu send timeouts, %llu errors); inputs clamped %llu, replaced %llu\n",
              static_cast<unsigned long long>(s.requests), static_cast<unsigned long long>(s.accepted),
              static_cast<unsigned long long>(s.rejected), static_cast<unsigned long long>(s.evicted),
              static_cast<unsigned long long>(s.fd_limit), static_cast<unsigned long long>(s.idle_closed),
              static_cast<unsigned long long>(s.stalled),
              static_cast<unsigned long long>(s.send_timeouts), static_cast<unsigned long long>(s.errors),
              static_cast<unsigned long long>(s.inputs.clamped), static_cast<unsigned long long>(s.inputs.replaced));
  return 0;
}

int run_csv(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 2, {"model", "in", "out"}, {}, {});
  const hr::Predictor predictor = hr::Predictor::from_file(a.require("model"));
  const std::string in = a.require("in");
  const std::string out = a.require("out");
  hr::GloveInputs g = hr::read_glove_inputs(in);
  // The server's input policy, so a file and a live stream give the same angles.
  hr::InputSanitizer sanitizer;
  for (Eigen::Index r = 0; r < g.inputs.rows(); ++r) {
    hr::RequestInputs x;
    for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(g.inputs(r, i));
    sanitizer.apply(x);
    for (int i = 0; i < 4; ++i) g.inputs(r, i) = x[static_cast<std::size_t>(i)];
  }
  hr::Recording rec;
  rec.source = out;
  rec.layout = predictor.layout();
  rec.angles = predictor.predict_batch(g.inputs);
  rec.inputs = std::move(g.inputs);
  rec.timestamps = std::move(g.timestamps);
  hr::write_recording(out, rec);
  std::printf("predicted %ld rows with %s; wrote %s", static_cast<long>(rec.angles.rows()), predictor.summary().c_str(),
              out.c_str());
  const auto& c = sanitizer.counts();
  if (c.clamped + c.replaced > 0) {
    std::printf(" (inputs: %llu clamped to [0, 1], %llu non-finite replaced)",
                static_cast<unsigned long long>(c.clamped), static_cast<unsigned long long>(c.replaced));
  }
  std::printf("\n");
  return 0;
}

void print_scalars(const char* indent, const nlohmann::json& j) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it->is_primitive()) std::printf("%s%-22s %s\n", indent, it.key().c_str(), it->dump().c_str());
  }
}

int run_info(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 2, {"model"}, {}, {});
  const std::string path = a.require("model");
  const hr::TrainedModel m = hr::load_trained_model(path);
  std::printf("model        %s\n", path.c_str());
  std::printf("summary      %s\n", m.summary().c_str());
  std::printf("layout       %s: %d fingers, %d angles; reply %zu bytes\n", m.layout.letters().c_str(),
              m.layout.n_fingers(), m.layout.n_angles(), hr::reply_bytes(m.layout.n_angles()));
  std::printf("encoding     %s\n", m.encoding->to_json().dump().c_str());
  std::printf("architecture %s\n", m.model->architecture().dump().c_str());
  std::printf("parameters   %zu\n", m.model->parameter_count());
  std::printf("context      %d frame(s)\n", m.context());
  std::printf("preprocessing %s\n", m.preprocessing.dump().c_str());
  const nlohmann::json& t = m.training;
  if (t.is_object() && !t.empty()) {
    std::printf("training:\n");
    print_scalars("  ", t);
    if (t.contains("figures") && t["figures"].is_object()) {
      std::printf("  figures:\n");
      print_scalars("    ", t["figures"]);
    }
    for (const char* files : {"train_files", "test_files"}) {
      if (t.contains(files) && t[files].is_array() && !t[files].empty()) {
        std::printf("  %s:\n", files);
        for (const auto& f : t[files]) std::printf("    %s\n", f.dump().c_str());
      }
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  hr::app::Utf8Args utf8(argc, argv);
  argv = utf8.argv();
  return hr::cli::run_main("handretarget-predict", kUsage, argc, argv, [&](const std::string& cmd) {
    if (cmd == "serve") return run_serve(argc, argv);
    if (cmd == "csv") return run_csv(argc, argv);
    if (cmd == "info") return run_info(argc, argv);
    throw hr::cli::UsageError("unknown command '" + cmd + "'; expected serve, csv or info");
  });
}
