// handretarget-predict: serve a trained model over TCP, predict a CSV file, describe a model,
// export it to ONNX, write a 3D viewer page (view.cpp), or drive another hand's rig (retarget,
// rig: rig_commands.cpp).
// Thin: parses flags, calls the library (and server.h for the socket loop). Errors end in one
// line on stderr and a non-zero exit.
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "common/cli.h"
#include "common/utf8_args.h"
#include "handretarget/core/cpu.h"
#include "handretarget/core/errors.h"
#include "handretarget/data/csv.h"
#include "handretarget/export/onnx_export.h"
#include "handretarget/io/model_checkpoint.h"
#include "handretarget/io/model_plan.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "replay.h"
#include "rig_commands.h"
#include "server.h"
#include "view.h"

namespace hr = handretarget;

namespace {

struct ServeArgs {
  hr::app::ServerOptions o;
  std::string model;
  bool allow_incomplete = false;
};
struct CsvArgs {
  std::string model, in, out;
  bool allow_incomplete = false;
  hr::PoseFilterOptions filters;
  hr::app::RigOptions rig;
  std::string poses;
};
struct ExportArgs {
  std::string model, out;
  hr::OnnxExportOptions o;
};

// serve and csv refuse an unfinished run's checkpoint (complete: false) unless --allow-incomplete.
// bytes: the file's, if already read (a pipe cannot be read twice); empty: read path.
hr::Predictor load_predictor(const std::string& path, bool allow_incomplete, const std::string& bytes = "") {
  hr::TrainedModel m = bytes.empty() ? hr::load_trained_model(path) : hr::parse_trained_model(bytes, path);
  if (!allow_incomplete) hr::require_complete_model(m, path, "pass --allow-incomplete");
  if (!hr::is_complete_model(m)) {
    std::fprintf(stderr, "warning: %s is an unfinished training run's checkpoint (complete: false); "
                 "used because of --allow-incomplete\n", path.c_str());
  }
  return hr::Predictor(std::move(m));
}

int run_serve(const ServeArgs& a) {
  const hr::app::ServerOptions& o = a.o;
  try {
    hr::app::validate(o);  // the ranges live beside the server that depends on them
  } catch (const std::invalid_argument& e) {
    throw hr::cli::UsageError(e.what());
  }
  // Load before binding: a bad model file must fail start-up, not the first request.
  const hr::Predictor predictor = load_predictor(a.model, a.allow_incomplete);
  hr::app::ServerOptions options = o;
  options.model_unfinished = !hr::is_complete_model(predictor.model());
  const hr::app::ServerStats s = hr::app::run_server(predictor, options, [&](const std::string& address) {
    std::printf("handretarget-predict: listening on %s; %s; %zu-byte replies; max-clients %d, idle-timeout %g s; cpu %s\n",
                address.c_str(), predictor.summary().c_str(), hr::reply_bytes(predictor.n_angles()),
                o.max_clients, o.idle_timeout_s, hr::cpu::describe().c_str());
    std::fflush(stdout);
  });
  std::printf("handretarget-predict: stopped; %llu requests, %llu connections (%llu refused over max-clients, "
              "%llu replaced by a newcomer, %llu refused out of descriptors, %llu idle, %llu stalled mid-frame, "
              "%llu send timeouts, %llu errors); inputs clamped %llu, replaced %llu; non-finite replies "
              "replaced %llu; protocol v2 connections %llu, hellos refused %llu; recorded %llu (%llu recording errors)\n",
              static_cast<unsigned long long>(s.requests), static_cast<unsigned long long>(s.accepted),
              static_cast<unsigned long long>(s.rejected), static_cast<unsigned long long>(s.evicted),
              static_cast<unsigned long long>(s.fd_limit), static_cast<unsigned long long>(s.idle_closed),
              static_cast<unsigned long long>(s.stalled),
              static_cast<unsigned long long>(s.send_timeouts), static_cast<unsigned long long>(s.errors),
              static_cast<unsigned long long>(s.inputs.clamped), static_cast<unsigned long long>(s.inputs.replaced),
              static_cast<unsigned long long>(predictor.non_finite_outputs()), static_cast<unsigned long long>(s.v2),
              static_cast<unsigned long long>(s.hellos_refused), static_cast<unsigned long long>(s.recordings),
              static_cast<unsigned long long>(s.record_errors));
  return 0;
}

int run_csv(const CsvArgs& a) {
  const std::string& model = a.model;
  const std::string& in = a.in;
  const std::string& out = a.out;
  if (a.rig.rig.empty() != a.poses.empty()) throw hr::cli::UsageError("csv: --rig and --poses go together");
  if (a.rig.rig.empty() && (!a.rig.side.empty() || a.rig.local)) {
    throw hr::cli::UsageError("csv: --side and --local describe the --rig poses; give --rig and --poses");
  }
  if (!a.rig.rig.empty() && a.filters.mirror) {
    throw hr::cli::UsageError("csv: --mirror with --rig would mirror twice; the rig's --side mirrors a right hand");
  }
  std::vector<hr::PathArg> inputs = {{"--model", model}, {"--in", in}};
  std::vector<hr::PathArg> outputs = {{"--out", out}};
  if (!a.poses.empty()) outputs.push_back({"--poses", a.poses});
  if (const std::string f = hr::app::rig_file_of(a.rig); !f.empty()) inputs.push_back({"--rig", f});
  hr::require_distinct_outputs(inputs, outputs);
  for (const hr::PathArg& o : outputs) hr::check_output_file(o);
  const hr::Predictor predictor = load_predictor(model, a.allow_incomplete);
  std::optional<hr::Rig> rig;
  if (!a.rig.rig.empty()) rig = hr::app::resolve_rig_option(a.rig);
  hr::GloveInputs g = hr::read_glove_inputs(in);
  // The server's input policy, so a file and a live stream give the same angles.
  hr::InputSanitizer sanitizer;
  hr::Recording rec;
  rec.source = out;
  rec.layout = predictor.layout();
  // Smoothing runs on the file's TimeStamp column; without one, on the logger's 20 Hz.
  rec.angles = hr::app::predict_glove_stream(predictor, g.inputs, sanitizer, a.filters, g.timestamps);
  rec.inputs = std::move(g.inputs);
  rec.timestamps = std::move(g.timestamps);
  hr::write_recording(out, rec);
  std::printf("predicted %ld rows with %s; wrote %s", static_cast<long>(rec.angles.rows()), predictor.summary().c_str(),
              out.c_str());
  if (rig) {
    const hr::RigApplier applier(*rig, rec.layout);
    hr::write_file_atomically(a.poses, hr::rig_poses_csv(applier, rec.angles, hr::app::pose_form(a.rig)));
    std::printf("; %s poses (%s hand) in %s", rig->name.c_str(), hr::side_name(rig->side), a.poses.c_str());
  }
  const auto& c = sanitizer.counts();
  if (c.clamped + c.replaced > 0) {
    std::printf(" (inputs: %llu clamped to [0, 1], %llu non-finite replaced)",
                static_cast<unsigned long long>(c.clamped), static_cast<unsigned long long>(c.replaced));
  }
  if (a.filters.smooth) {
    std::printf("; smoothed (One Euro %g,%g) on %s", a.filters.one_euro.min_cutoff_hz, a.filters.one_euro.beta,
                rec.timestamps.empty() ? "a 20 Hz clock (no TimeStamp column)" : "the TimeStamp column");
  }
  if (a.filters.mirror) std::printf("; mirrored");
  if (const std::uint64_t n = predictor.non_finite_outputs(); n > 0) {
    std::printf("; %llu non-finite replies replaced by the last good one", static_cast<unsigned long long>(n));
  }
  std::printf("\n");
  return 0;
}

int run_export(const ExportArgs& a) {
  const hr::OnnxExport e = hr::export_onnx_file(a.model, a.out, a.o);
  std::string ops;
  for (const auto& [op, n] : e.operators) ops += (ops.empty() ? "" : " ") + op;
  std::printf("wrote %s: opset %d (this graph: %d..%d), %zu nodes, %zu bytes (%zu of weights); operators: %s\n",
              a.out.c_str(), e.opset, e.lowest_opset, e.highest_opset, e.nodes, e.bytes.size(), e.weight_bytes,
              ops.c_str());
  return 0;
}

void print_scalars(const char* indent, const nlohmann::json& j) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it->is_primitive()) std::printf("%s%-22s %s\n", indent, it.key().c_str(), it->dump().c_str());
  }
}

int run_info(const std::string& path) {
  const std::string cpu = hr::cpu::describe();  // a bad HANDRETARGET_CPU fails before any output
  const hr::TrainedModel m = hr::load_trained_model(path);
  std::printf("model        %s\n", path.c_str());
  std::printf("summary      %s\n", m.summary().c_str());
  if (!hr::is_complete_model(m)) {
    std::printf("complete     no: an unfinished training run's checkpoint (best epoch %s); serve and csv "
                "refuse it without --allow-incomplete\n",
                m.training.contains("best_epoch") ? m.training["best_epoch"].dump().c_str() : "unknown");
  }
  std::printf("layout       %s: %d fingers, %d angles; reply %zu bytes\n", m.layout.letters().c_str(),
              m.layout.n_fingers(), m.layout.n_angles(), hr::reply_bytes(m.layout.n_angles()));
  std::printf("encoding     %s\n", m.encoding->to_json().dump().c_str());
  std::printf("architecture %s\n", m.model->architecture().dump().c_str());
  std::printf("parameters   %zu\n", m.model->parameter_count());
  std::printf("cpu kernels  %s\n", cpu.c_str());
  std::printf("context      %d frame(s)\n", m.context());
  std::printf("file format  version %u%s\n", m.format_version,
              m.header_protected ? " (header and data covered by the file CRC-32)"
                                 : " (unprotected header: no checksum covers it; this build writes version 2)");
  std::printf("preprocessing %s\n", m.preprocessing.dump().c_str());
  const nlohmann::json& t = m.training;
  if (t.is_object() && !t.empty()) {
    std::printf("training:\n");
    print_scalars("  ", t);
    if (t.contains("figures") && t["figures"].is_object()) {
      std::printf("  figures:\n");
      print_scalars("    ", t["figures"]);
    }
    if (t.contains("finetune") && t["finetune"].is_object()) {
      // The lineage (docs/adaptation.md): what it was fine-tuned from and on.
      const nlohmann::json& f = t["finetune"];
      std::printf("  fine-tuned from:\n    %s\n", f.contains("base_model") ? f["base_model"].dump().c_str() : "null");
      if (f.contains("data_files") && f["data_files"].is_array()) {
        std::printf("  fine-tuned on:\n");
        for (const auto& d : f["data_files"]) std::printf("    %s\n", d.dump().c_str());
      }
      print_scalars("  finetune.", f);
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

// --smooth MIN_CUTOFF,BETA[,D_CUTOFF] and --mirror, for serve and csv. The library parses and
// range-checks the smoothing values, so a bad one is a usage error naming the option and ranges.
void define_filters(CLI::App& cmd, hr::PoseFilterOptions& f, const char* time_source) {
  const CLI::Validator one_euro(
      [](std::string& s) -> std::string {
        try {
          hr::parse_one_euro(s, "--smooth");
          return std::string();
        } catch (const hr::ConfigError& e) {
          const std::string m = e.what();
          const std::string prefix = "--smooth: ";  // CLI11 names the option itself
          return m.rfind(prefix, 0) == 0 ? m.substr(prefix.size()) : m;
        }
      },
      "");
  cmd.add_option_function<std::string>(
         "--smooth", [&f](const std::string& s) { f.one_euro = hr::parse_one_euro(s, "--smooth"); f.smooth = true; },
         std::string("One Euro filter on each joint's rotation: cut-off MIN_CUTOFF Hz at rest, rising by BETA Hz per "
                     "rad/s of joint speed (optional third value: the speed's cut-off, default 1 Hz); frame times: ") +
             time_source + ". Off by default; 4,3 is the measured recommendation (docs/prediction.md)")
      ->type_name("MIN_CUTOFF,BETA")
      ->check(one_euro);
  cmd.add_flag("--mirror", f.mirror,
               "mirror every joint rotation across the hand's sagittal plane: a model of one hand drives the other "
               "(docs/rotations.md)");
}

void define_serve(CLI::App& cmd, ServeArgs& a) {
  hr::app::ServerOptions& o = a.o;
  cmd.add_option("--model", a.model, "the model file")->required()->type_name("FILE");
  cmd.add_option("--host", o.host, "address to bind; a non-loopback one needs --allow-remote")
      ->capture_default_str()
      ->type_name("ADDR");
  cmd.add_option("--port", o.port, "TCP port; 0 picks a free one (the ready line names it)")
      ->capture_default_str()
      ->transform(hr::cli::in_range(0, 65535));
  cmd.add_option("--max-clients", o.max_clients,
                 "connections served at once; when all are taken a newcomer replaces the connection longest "
                 "without a complete request (none within the last second)")
      ->capture_default_str()
      ->transform(hr::cli::in_range(1, hr::app::kMaxClientsLimit));
  // Durations: seconds in 0..86400, 0 = never (the server's validate() holds the range).
  const auto seconds = hr::cli::in_range(0.0, 86400.0);
  cmd.add_option("--idle-timeout", o.idle_timeout_s, "close a connection that completed no request this long; 0 = never")
      ->capture_default_str()
      ->type_name("S")
      ->transform(seconds);
  cmd.add_option("--frame-timeout", o.frame_timeout_s,
                 "close a connection that began a frame and has not finished it this long; 0 = never")
      ->capture_default_str()
      ->type_name("S")
      ->transform(seconds);
  cmd.add_option("--send-timeout", o.send_timeout_s,
                 "close a connection whose replies make no progress this long; 0 = never")
      ->capture_default_str()
      ->type_name("S")
      ->transform(seconds);
  cmd.add_option("--drain-timeout", o.drain_timeout_s,
                 "after SIGINT/SIGTERM/SIGHUP, force-close what is left after this long")
      ->capture_default_str()
      ->type_name("S")
      ->transform(seconds);
  cmd.add_option("--busy-poll", o.busy_poll_us,
                 "after the last request keep polling this many microseconds before sleeping (0: always sleep): a "
                 "client in a tight loop is answered without a thread wake-up")
      ->capture_default_str()
      ->type_name("US")
      ->transform(hr::cli::in_range(0.0, 1e6));
  cmd.add_flag("--allow-remote", o.allow_remote, "allow a non-loopback --host (there is no authentication)");
  define_filters(cmd, o.filters, "each request's arrival time");
  cmd.add_option("--record", o.record_dir,
                 "write each connection's requests and replies to DIR/<start time>-<side>-<n>.csv (the Unity logger's "
                 "format plus SenderTime and Status) and its options to a .json beside it; created if missing, "
                 "existing files are never overwritten (docs/wire-protocol.md)")
      ->type_name("DIR");
  cmd.add_flag("--allow-incomplete", a.allow_incomplete,
               "serve a model whose training did not finish (a MODEL.partial checkpoint, \"complete\": false)");
}

void define_csv(CLI::App& cmd, CsvArgs& a) {
  cmd.add_option("--model", a.model, "the model file")->required()->type_name("FILE");
  cmd.add_option("--in", a.in, "glove inputs (the 4 input columns; TimeStamp kept if present)")
      ->required()
      ->type_name("glove.csv");
  cmd.add_option("--out", a.out, "the predicted angles, in the Unity logger's format")
      ->required()
      ->type_name("angles.csv");
  cmd.add_flag("--allow-incomplete", a.allow_incomplete,
               "use a model whose training did not finish (a MODEL.partial checkpoint)");
  define_filters(cmd, a.filters, "the TimeStamp column, or 0.05 s apart (the logger's 20 Hz) without one");
  hr::app::define_rig_options(cmd, a.rig, false);
  cmd.add_option("--poses", a.poses, "with --rig: the predicted poses on the rig (the POSES.csv of retarget)")
      ->type_name("POSES.csv");
}

void define_export(CLI::App& cmd, ExportArgs& a) {
  cmd.add_option("--model", a.model, "the model file")->required()->type_name("FILE");
  cmd.add_option("--out", a.out, "the ONNX file to write (never one of the inputs)")->required()->type_name("MODEL.onnx");
  cmd.add_option("--opset", a.o.opset, "ONNX opset; refused, naming the operator, if the graph cannot be written in it")
      ->capture_default_str()
      ->transform(hr::cli::in_range(1, 1000));
  cmd.add_flag("--mirror", a.o.mirror,
               "end the graph in the mirroring of serve/csv --mirror: a model of one hand drives the other "
               "(docs/rotations.md)");
  cmd.add_flag("--allow-incomplete", a.o.allow_incomplete,
               "export a model whose training did not finish (a MODEL.partial checkpoint, \"complete\": false)");
}

}  // namespace

int main(int argc, char** argv) {
  hr::app::Utf8Args utf8(argc, argv);
  argv = utf8.argv();
  CLI::App app("handretarget-predict: glove inputs -> hand joint angles with a trained model", "handretarget-predict");
  app.require_subcommand(1);
  ServeArgs serve_args;
  CsvArgs csv_args;
  ExportArgs export_args;
  std::string info_model;
  std::string upgrade_model, upgrade_out;
  CLI::App* serve = hr::cli::add_command(
      app, "serve", "serve the glove protocol over TCP",
      "The protocol (docs/wire-protocol.md): 16-byte requests of 4 little-endian float32, replies of n_angles\n"
      "little-endian float32 degrees. A connection that begins with a protocol v2 hello sets its own side, mirroring,\n"
      "smoothing and timestamps (--smooth/--mirror are the defaults of the others) and gets replies with a status\n"
      "byte. SIGINT/SIGTERM/SIGHUP drain and exit 0. A model whose training did not finish (\"complete\": false) is\n"
      "refused without --allow-incomplete.");
  define_serve(*serve, serve_args);
  CLI::App* csv = hr::cli::add_command(
      app, "csv", "predict every row of a glove CSV file",
      "Rows are predicted in file order, as one stream (the server's input policy applies), and written in the\n"
      "Unity logger's format: TimeStamp (if the input has it), the layout's angle columns, the 4 inputs.");
  define_csv(*csv, csv_args);
  CLI::App* info = app.add_subcommand("info", "describe a model: layout, encoding, architecture, training figures");
  info->add_option("--model", info_model, "the model file")->required()->type_name("FILE");
  CLI::App* upgrade = hr::cli::add_command(
      app, "upgrade", "rewrite a model file of an older format version in the current one",
      "Reads a version-1 or version-2 model file and writes the same model as version 3, which adds the plan\n"
      "section (the whole prediction as a step list, docs/model-format.md) that the C# runtime reads. --out must\n"
      "not exist; a file already of the current version is refused.");
  upgrade->add_option("--model", upgrade_model, "the older model file")->required()->type_name("FILE");
  upgrade->add_option("--out", upgrade_out, "the new model file (must not exist)")->required()->type_name("FILE");
  CLI::App* exp = hr::cli::add_command(
      app, "export", "write the whole prediction pipeline as an ONNX model",
      "Input glove [N, T, 4]; outputs angles [N, n_angles] (degrees, what the server replies) and rotations\n"
      "[N, joints, 4] (unit quaternions, Unity's x, y, z, w). The input policy, network, decoding and the reply\n"
      "guard (a non-finite reply becomes the open-hand reply) are in the graph (docs/onnx.md). A model whose\n"
      "training did not finish (\"complete\": false) is refused without --allow-incomplete.");
  define_export(*exp, export_args);
  hr::app::ReplayArgs replay_args;
  CLI::App* replay = hr::cli::add_command(
      app, "replay", "play a glove log to a running server (protocol v2) at its timestamps and time the replies",
      "Rows are sent at the log's TimeStamp (20 Hz without one), divided by --speed, each with its time, so the\n"
      "server smooths on the log's clock; the replies are written in the Unity logger's format. Prints latency\n"
      "p50/p99/max and how late each send was. --check --model FILE compares every reply with csv on the log.");
  hr::app::define_replay(*replay, replay_args);
  hr::app::ViewArgs view_args;
  view_args.argv0 = argv[0];
  CLI::App* view = hr::cli::add_command(
      app, "view", "write a 3D viewer page: recorded, predicted and baseline hands, errors, live sliders",
      "DIR/index.html opens from file:// and needs nothing from the network (docs/viewer.md). DIR must be\n"
      "missing, empty or made by an earlier `view`; the page's files are replaced, nothing else is touched.");
  hr::app::define_view(*view, view_args);
  hr::app::RetargetArgs retarget_args;
  CLI::App* retarget = hr::cli::add_command(
      app, "retarget", "apply a hand rig (OpenXR, XR Hands, WebXR hand, VRM, a rig file) to angle rows",
      "Each row's joint angles become the rig's joint poses (docs/rigs.md): POSES.csv has a frame column, then per\n"
      "joint <joint>.px,.py,.pz,.qx,.qy,.qz,.qw relative to the rig's root in its own units and handedness (unit\n"
      "quaternions, qw >= 0); with --local, <joint>.qx,.qy,.qz,.qw relative to each joint's parent.");
  hr::app::define_retarget(*retarget, retarget_args);
  hr::app::RigArgs rig_args;
  CLI::App* rig = hr::cli::add_command(
      app, "rig", "write a rig file: from a skinned glTF/GLB/VRM hand, or a standard joint set",
      "--from reads the skin's hand bones (VRM humanoid, else WebXR, Mixamo, Rigify or Unity-style names) and\n"
      "refuses naming the bones it could not place; --standard places openxr, xr-hands or vrm1 joints on our\n"
      "skeleton's flat open hand (docs/rigs.md).");
  hr::app::define_rig(*rig, rig_args);

  app.footer("What each command refuses and what a crash can leave: docs/reliability.md.");
  const std::string first = argc > 1 ? argv[1] : "";
  if (argc == 1 || first == "help") {
    std::fputs(app.help().c_str(), stdout);
    return argc == 1 ? 2 : 0;
  }
  if (const int code = hr::cli::check_command(app, argc, argv); code >= 0) return code;
  return hr::cli::run_main(app, argc, argv, [&] {
    if (*serve) return run_serve(serve_args);
    if (*csv) return run_csv(csv_args);
    if (*exp) return run_export(export_args);
    if (*upgrade) {
      const hr::TrainedModel m = hr::upgrade_model_file(upgrade_model, upgrade_out);
      std::printf("wrote %s: model format version %u (was %u), with its plan section; %s\n", upgrade_out.c_str(),
                  hr::kModelFormatVersion, m.format_version, m.summary().c_str());
      return 0;
    }
    if (*replay) {
      return hr::app::run_replay(replay_args, [&](const std::string& path) {
        return load_predictor(path, replay_args.allow_incomplete);
      });
    }
    if (*retarget) return hr::app::run_retarget(retarget_args);
    if (*rig) return hr::app::run_rig(rig_args);
    if (*view) {
      return hr::app::run_view(view_args, [&](const std::string& bytes) {
        return load_predictor(view_args.model, view_args.allow_incomplete, bytes);
      });
    }
    return run_info(info_model);
  });
}
