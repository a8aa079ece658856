#include "handretarget/export/onnx_export.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/data/rotation.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_checkpoint.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/io/sha256.h"

namespace handretarget {

namespace {

constexpr const char* kProducer = "handretarget";

// The server's InputSanitizer within one window [N, T, 4]: a frame's non-finite value takes the
// previous frame's (already sanitised) value, the oldest frame's takes 0; finite values are
// clamped. Clip alone would keep NaN, hence the explicit IsNaN/IsInf.
OnnxValue lower_input_policy(const OnnxValue& glove, int context) {
  OnnxGraph& g = glove.graph();
  OnnxGraph::Scope scope(g, "input_policy");
  const OnnxValue lo = g.scalar(0.0f), hi = g.scalar(1.0f);
  auto bad = [](const OnnxValue& v) { return v.unary("IsNaN") || v.unary("IsInf"); };
  auto clip = [&](const OnnxValue& v) { return g.op("Clip", {v, lo, hi}); };
  if (context == 1) return bad(glove).select(0.0f, clip(glove));
  std::vector<OnnxValue> frames;
  OnnxValue previous;
  for (int t = 0; t < context; ++t) {
    const OnnxValue f = glove.take(1, t);  // [N, 4]
    previous = t == 0 ? bad(f).select(0.0f, clip(f)) : bad(f).select(previous, clip(f));
    frames.push_back(previous.reshape({0, 1, kGloveInputs}));
  }
  return onnx_concat(frames, 1);
}

// angles [N, 3 J] -> [N, J, 4] quaternions (x, y, z, w).
OnnxValue lower_rotations(const OnnxValue& angles, int joints) {
  OnnxGraph::Scope scope(angles.graph(), "rotations");
  const OnnxValue triples = angles.reshape({0, joints, kAnglesPerJoint});
  const OnnxQuat q = lower_unity_euler_to_quat_onnx({triples.take(2, 0), triples.take(2, 1), triples.take(2, 2)});
  std::vector<OnnxValue> parts;
  for (const OnnxValue* c : {&q.x, &q.y, &q.z, &q.w}) parts.push_back(c->reshape({0, joints, 1}));
  return onnx_concat(parts, 2);
}

void check_exportable(const TrainedModel& m) {
  if (!m.model || !m.encoding) throw ConfigError("ONNX export: the model file has no model or encoding");
  if (m.model->io().frame_inputs != kGloveInputs) {
    throw ConfigError("ONNX export: the model takes " + std::to_string(m.model->io().frame_inputs) +
                      " inputs per frame; the glove graph has " + std::to_string(kGloveInputs));
  }
  if (m.outputs_are_components() && !m.pca) {
    throw ConfigError("ONNX export: synergy mode pca-output without a PCA in the model file");
  }
}

// The reply guard of serve/predictor.h, which csv and serve apply: a model whose weights
// overflow for some inputs gives NaN or Inf there, and a runtime must never be handed those.
// Each row [N, n_angles] with any non-finite angle becomes `fallback` (the model's reply to the
// open hand, or zeros if that is not finite either: Predictor::neutral_pose). A graph has no
// stream, so it cannot answer with the stream's last good reply as the server does; the
// replacement is the one a stream gives before its first good reply.
OnnxValue lower_reply_guard(const OnnxValue& angles, const std::vector<float>& fallback) {
  OnnxGraph& g = angles.graph();
  OnnxGraph::Scope scope(g, "reply_guard");
  const auto n = static_cast<std::int64_t>(fallback.size());
  // Non-finite angles per row, as a product with ones: MatMul exists in every opset.
  const OnnxValue bad = (angles.unary("IsNaN") || angles.unary("IsInf")).to_float();
  const OnnxValue count = bad.matmul(g.add_floats("ones", {n, 1}, std::vector<float>(fallback.size(), 1.0f)));
  return (count > 0.0f).select(g.add_floats("fallback", {1, n}, fallback), angles);
}

// What the guard replaces a non-finite reply with (see lower_reply_guard).
std::vector<float> neutral_pose(const TrainedModel& m) {
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(1, kGloveInputs * m.context());
  const Eigen::MatrixXd a = m.predict_angles(zero);
  std::vector<float> out(static_cast<std::size_t>(a.cols()), 0.0f);
  bool finite = true;
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    out[static_cast<std::size_t>(c)] = static_cast<float>(a(0, c));
    finite = finite && std::isfinite(out[static_cast<std::size_t>(c)]);
  }
  if (!finite) std::fill(out.begin(), out.end(), 0.0f);
  return out;
}

// Model outputs -> "angles" and "rotations" outputs of g (the part export_decode_onnx shares);
// with a fallback, the angles pass the reply guard first.
void add_decoding(OnnxGraph& g, const TrainedModel& m, OnnxValue scaled, bool mirror,
                  const std::vector<float>* fallback = nullptr) {
  const int n_angles = m.layout.n_angles(), joints = m.layout.n_joints();
  OnnxValue angles = m.encoding->lower_decode_onnx(m.scaler.lower_inverse_onnx(scaled));
  if (fallback) angles = lower_reply_guard(angles, *fallback);
  if (mirror) {
    // mirror_angles_deg: y and z negated, -180 written as 180 (the canonical range).
    OnnxGraph::Scope s(g, "mirror");
    std::vector<float> signs(static_cast<std::size_t>(n_angles), -1.0f);
    for (std::size_t i = 0; i < signs.size(); i += kAnglesPerJoint) signs[i] = 1.0f;
    angles = lower_canonical_degrees_onnx(angles * g.add_floats("signs", {n_angles}, signs));
  }
  const OnnxDim n = OnnxDim::named("N");
  g.add_output(angles, "angles", OnnxType::kFloat, {n, OnnxDim::fixed(n_angles)},
               "joint angles in degrees, (-180, 180], columns " + m.layout.letters() +
                   " finger-major, joints 1..3, axes x, y, z (Unity Euler, R = Ry Rx Rz)");
  g.add_output(lower_rotations(angles, joints), "rotations", OnnxType::kFloat,
               {n, OnnxDim::fixed(joints), OnnxDim::fixed(4)},
               "per joint a unit quaternion (x, y, z, w), Unity's order, relative to the palm");
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : ",") + s;
  return out;
}

OnnxExport finish(const OnnxGraph& g, const OnnxMetadata& meta, const std::string& doc,
                  const OnnxExportOptions& options) {
  OnnxExport e;
  e.bytes = g.serialize(options.opset, meta, kProducer, doc);
  e.opset = options.opset;
  const OnnxGraph::OpsetRange r = g.opset_range();
  e.lowest_opset = r.lowest;
  e.highest_opset = r.highest;
  e.nodes = g.node_count();
  e.weight_bytes = g.initializer_bytes();
  e.operators = g.operator_counts();
  return e;
}

}  // namespace

OnnxExport export_onnx(const TrainedModel& m, const OnnxModelSource& source, const OnnxExportOptions& options) {
  check_exportable(m);
  OnnxGraph g("handretarget");
  const int context = m.context();
  const OnnxValue glove =
      g.add_input("glove", OnnxType::kFloat,
                  {OnnxDim::named("N"), OnnxDim::fixed(context), OnnxDim::fixed(kGloveInputs)},
                  "glove windows, oldest frame first: ThumbClosure, IndexClosure, MiddleClosure, "
                  "ThumbAbduction, nominally in [0, 1]");
  const OnnxValue x = lower_input_policy(glove, context);
  OnnxValue y;
  {
    OnnxGraph::Scope s(g, m.model->kind());
    y = m.model->lower_onnx(x);
  }
  if (m.outputs_are_components()) y = m.pca->lower_inverse_onnx(y);
  const std::vector<float> fallback = neutral_pose(m);
  add_decoding(g, m, y, options.mirror, &fallback);

  const OnnxMetadata meta = {
      {"layout", m.layout.letters()},
      {"angle_columns", join(m.layout.angle_columns())},
      {"joint_names", join(m.layout.joint_names())},
      {"encoding", m.encoding->to_json().dump()},
      {"context", std::to_string(context)},
      {"model_kind", m.model->kind()},
      {"synergy_mode", enum_name(m.synergy_mode, kSynergyModeNames)},
      {"mirror", options.mirror ? "true" : "false"},
      {"model_format_version", std::to_string(source.format_version)},
      {"model_sha256", source.sha256},
      {"summary", m.summary()},
  };
  return finish(g, meta, "handretarget prediction pipeline exported from " + source.name + " (" + m.summary() + ")",
                options);
}

OnnxExport export_decode_onnx(const TrainedModel& m, const OnnxExportOptions& options) {
  check_exportable(m);
  OnnxGraph g("handretarget_decode");
  const OnnxValue encoded = g.add_input(
      "encoded", OnnxType::kFloat, {OnnxDim::named("N"), OnnxDim::fixed(m.scaler.n_features())},
      "encoded targets in the scaler's standardised space");
  add_decoding(g, m, encoded, options.mirror);
  return finish(g, {{"encoding", m.encoding->to_json().dump()}}, "handretarget decoder", options);
}

OnnxExport export_onnx_file(const std::string& model_path, const std::string& out_path,
                            const OnnxExportOptions& options) {
  std::error_code ec;
  if (std::filesystem::equivalent(model_path, out_path, ec)) {
    throw ConfigError("--out " + out_path + " is the model file " + model_path +
                      " itself; choose another output path");
  }
  check_output_file({"--out", out_path});
  const std::string bytes = read_model_file(model_path);
  const TrainedModel m = parse_trained_model(bytes, model_path);
  // As csv and serve: an unfinished run's checkpoint is exported only when asked for.
  if (!options.allow_incomplete) require_complete_model(m, model_path, "pass --allow-incomplete");
  // The format version is bytes 8..11 (io/model_file.h); the parser has checked it.
  std::uint32_t version = 0;
  for (int b = 0; b < 4; ++b) {
    version |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[8 + static_cast<std::size_t>(b)])) << (8 * b);
  }
  const OnnxModelSource source{std::filesystem::path(model_path).filename().string(), sha256_hex(bytes), version};
  OnnxExport e = export_onnx(m, source, options);
  write_file_atomically(out_path, e.bytes);
  return e;
}

}  // namespace handretarget
