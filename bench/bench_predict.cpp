// Single-sample prediction latency (RELIABILITY.md S16): the Predictor's hot path and the
// server's per-request work without sockets. Models are the published FCNN shape trained for
// one epoch on synthetic data (latency does not depend on how well a model is trained).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "handretarget/data/encoding.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/models/inference.h"
#include "handretarget/serve/hello.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "handretarget/train/config.h"
#include "handretarget/train/trainer.h"
#include "predict/recorder.h"

namespace hr = handretarget;

namespace {

// The published FCNN (512-256-128-64), one epoch, cached per (context, fingers).
const hr::Predictor& published_fcnn(int context, int fingers) {
  static std::map<std::pair<int, int>, std::unique_ptr<hr::Predictor>> cache;
  auto& slot = cache[{context, fingers}];
  if (!slot) {
    hr::SynthOptions so;
    so.fingers = fingers;
    so.rows = 400;
    const hr::Recording rec = hr::synthesize(so);
    const nlohmann::json cfg = {{"data", {{"context", context}}}, {"training", {{"epochs", 1}}}};
    hr::TrainResult r = hr::train_model(hr::TrainConfig::from_json(cfg, "bench"), {rec}, {}, hr::TrainOptions{});
    slot = std::make_unique<hr::Predictor>(std::move(r.model));
  }
  return *slot;
}

void BM_PredictorStream(benchmark::State& state) {
  const hr::Predictor& p = published_fcnn(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  hr::Predictor::Stream s = p.make_stream();
  std::vector<float> angles(static_cast<std::size_t>(p.n_angles()));
  float in[4] = {0.2f, 0.4f, 0.6f, 0.8f};
  for (auto _ : state) {
    in[0] = in[0] < 0.9f ? in[0] + 0.001f : 0.1f;  // a changing input, as from a glove
    s.predict(in, angles.data());
    benchmark::DoNotOptimize(angles.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(p.summary());
}
BENCHMARK(BM_PredictorStream)->ArgNames({"context", "fingers"})->Args({1, 3})->Args({1, 5})->Args({3, 3});

// Assemble, sanitise, predict and encode one 16-byte request: the server's work per request.
void BM_ServerFrame(benchmark::State& state) {
  const hr::Predictor& p = published_fcnn(1, 5);
  hr::Predictor::Stream s = p.make_stream();
  hr::FrameAssembler assembler;
  hr::InputSanitizer sanitizer;
  std::vector<float> angles(static_cast<std::size_t>(p.n_angles()));
  std::vector<std::byte> reply(hr::reply_bytes(p.n_angles()));
  std::byte req[hr::kRequestBytes];
  hr::encode_request({0.2f, 0.4f, 0.6f, 0.8f}, req);
  for (auto _ : state) {
    assembler.feed(req);
    hr::RequestInputs in;
    while (assembler.next(in)) {
      sanitizer.apply(in);
      s.predict(in.data(), angles.data());
      hr::encode_reply(angles, reply.data());
    }
    benchmark::DoNotOptimize(reply.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ServerFrame);

// The same with protocol v2 framing (a 24-byte timed request, the status byte from the
// sanitiser's counts and the stream's reply guard, a 4-byte reply header): what v2 adds per
// request over BM_ServerFrame.
void BM_ServerFrameV2(benchmark::State& state) {
  const hr::Predictor& p = published_fcnn(1, 5);
  hr::Predictor::Stream s = p.make_stream();
  hr::FrameAssembler assembler;
  assembler.set_frame_bytes(hr::kTimedRequestBytes);
  hr::InputSanitizer sanitizer;
  std::vector<float> angles(static_cast<std::size_t>(p.n_angles()));
  std::vector<std::byte> reply(hr::v2_reply_bytes(p.n_angles()));
  std::byte req[hr::kTimedRequestBytes];
  double t = 0.0;
  for (auto _ : state) {
    hr::encode_v2_request({0.2f, 0.4f, 0.6f, 0.8f}, true, t += 0.05, req);
    assembler.feed(req);
    while (const std::byte* f = assembler.next_frame()) {
      if (hr::is_hello_magic(f)) state.SkipWithError("hello magic");
      hr::RequestInputs in;
      double sender = 0.0;
      hr::decode_v2_request(f, true, in, sender);
      const hr::SanitizerCounts before = sanitizer.counts();
      sanitizer.apply(in);
      std::uint8_t status = 0;
      if (sanitizer.counts().clamped != before.clamped) status |= hr::kStatusClamped;
      if (sanitizer.counts().replaced != before.replaced) status |= hr::kStatusNotFinite;
      const std::uint64_t held = s.non_finite_outputs();
      s.predict(in.data(), angles.data(), sender);
      if (s.non_finite_outputs() != held) status |= hr::kStatusReplyHeld;
      hr::encode_v2_reply(status, angles, reply.data());
    }
    benchmark::DoNotOptimize(reply.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ServerFrameV2);

// serve --record's cost per request: one row (arrival time, 45 reply angles, 4 inputs, sender
// time, status) formatted into the connection's buffer, and its share of the 64 KiB writes to
// the file (in the system's temporary directory).
void BM_RecordRow(benchmark::State& state) {
  const hr::Predictor& p = published_fcnn(1, 5);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("handretarget-bench-record-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<float> angles(static_cast<std::size_t>(p.n_angles()));
  hr::Predictor::Stream s = p.make_stream();
  const float in[4] = {0.2f, 0.4f, 0.6f, 0.8f};
  s.predict(in, angles.data());
  hr::HelloOptions o;
  o.side = hr::GloveSide::kLeft;
  o.timestamps = true;
  {
    hr::app::SessionRecorder rec(dir.string(), std::chrono::system_clock::now(), 1, 2, o, p.layout(), p.summary());
    double t = 0.0;
    for (auto _ : state) {
      t += 0.0111;
      rec.row(t, t - 0.0005, {0.2f, 0.4f, 0.6f, 0.8f}, 0, angles);
    }
    rec.flush();
    state.SetBytesProcessed(static_cast<std::int64_t>(std::filesystem::file_size(rec.path())));
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_RecordRow);

void BM_PredictBatch(benchmark::State& state) {
  const hr::Predictor& p = published_fcnn(1, 5);
  const Eigen::MatrixXd inputs = (Eigen::MatrixXd::Random(state.range(0), 4).array() + 1.0) / 2.0;
  for (auto _ : state) {
    Eigen::MatrixXd out = p.predict_batch(inputs);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_PredictBatch)->Arg(1024);

// The model alone (what the "predict, one sample" rows time, as torch_latency.py's
// model(x1)): the published architectures for 3 fingers (40 encoded outputs), random weights,
// through compile_inference's plan (plan:1) or the generic graph-free forward (plan:0).
std::unique_ptr<hr::Model> published_model(const char* type, int context) {
  const auto enc = hr::make_encoding(hr::HandLayout::from_letters("TIM"), {{"name", "euler-sincos"}});
  hr::ModelIo io;
  io.context = context;
  io.outputs = enc->n_encoded();
  io.finger_sizes = enc->finger_sizes();
  auto m = hr::make_model({{"type", type}}, io, 3);
  m->eval();
  return m;
}

void run_plan(benchmark::State& state, const char* type, int context) {
  const auto model = published_model(type, context);
  const auto plan = state.range(0) ? hr::compile_inference(*model) : hr::compile_generic_inference(*model);
  auto ws = plan->make_workspace();
  std::vector<float> x(static_cast<std::size_t>(plan->input_size()), 0.5f);
  std::vector<float> y(static_cast<std::size_t>(plan->output_size()));
  for (auto _ : state) {
    x[0] = x[0] < 0.9f ? x[0] + 0.001f : 0.1f;
    plan->run(x.data(), y.data(), *ws);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
}

void BM_InferFcnn(benchmark::State& state) { run_plan(state, "fcnn", 1); }
BENCHMARK(BM_InferFcnn)->ArgName("plan")->Arg(1)->Arg(0);

void BM_InferTransformer(benchmark::State& state) {
  run_plan(state, "transformer", static_cast<int>(state.range(1)));
}
BENCHMARK(BM_InferTransformer)->ArgNames({"plan", "context"})->Args({1, 1})->Args({1, 8})
    ->Args({0, 1})->Args({0, 8});

}  // namespace

BENCHMARK_MAIN();
