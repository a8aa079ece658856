// A trained model's whole prediction pipeline as one ONNX model, so runtimes without our C++ (Unity
// Sentis, ONNX Runtime in a browser, Python or C#) compute what handretarget-predict does:
// docs/onnx.md.
//
// The graph, built from each layer's own lowering (lower_onnx beside its forward):
//   input  "glove"     float32 [N, T, 4]: T = the model's context, oldest frame first; raw glove
//                      values ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction
//   input policy       the server's (serve/protocol.h InputSanitizer) within the window: finite
//                      values clamped to [0, 1]; NaN/±Inf take the same input's value in the
//                      previous frame of the window (after this rule), 0 in the oldest frame
//   network            Model::lower_onnx; then the inverse PCA (synergy pca-output), the inverse
//                      target scaler and the encoding's decoder (TargetEncoding::lower_decode_onnx)
//   reply guard        a row with any non-finite angle (weights that overflow for some inputs)
//                      becomes the model's reply to the open hand, or zeros if that is not finite
//                      (serve/predictor.h's guard; a graph has no stream, so not the last good reply)
//   output "angles"    float32 [N, n_angles], degrees in (-180, 180], layout order: the server's reply
//   output "rotations" float32 [N, joints, 4], unit quaternions (x, y, z, w) in Unity's order, each
//                      joint's rotation relative to the palm, from the angles above
// With OnnxExportOptions::mirror the graph ends in the mirroring (metadata "mirror": "true").
// Metadata props name the layout, angle columns, joints, encoding, context, model kind, synergy
// mode, the model file's format version and its SHA-256.
//
// Throws ConfigError for an opset the graph cannot be written in (naming the operator), IoError
// and ParseError from reading the model file, IoError for the output.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "handretarget/io/trained_model.h"

namespace handretarget {

inline constexpr int kDefaultOnnxOpset = 15;

struct OnnxExportOptions {
  int opset = kDefaultOnnxOpset;
  // Mirror every joint for the other hand, as `--mirror` in serve/csv (docs/rotations.md): the
  // angles (x, y, z) -> (x, -y, -z) in the canonical range, the rotations (x, -y, -z, w).
  bool mirror = false;
  // export_onnx_file: export an unfinished training run's checkpoint ("complete": false), as
  // `--allow-incomplete` in serve/csv; refused otherwise.
  bool allow_incomplete = false;
};

// Where the model came from, for the metadata.
struct OnnxModelSource {
  std::string name;             // file name, for the doc string
  std::string sha256;           // of the model file's bytes
  std::uint32_t format_version = 0;
};

struct OnnxExport {
  std::string bytes;  // the ModelProto
  int opset = 0;
  int lowest_opset = 0, highest_opset = 0;  // what this graph could have been written in
  std::size_t nodes = 0;
  std::size_t weight_bytes = 0;  // float initializers
  std::map<std::string, int> operators;  // operator type -> nodes
};

OnnxExport export_onnx(const TrainedModel& model, const OnnxModelSource& source,
                       const OnnxExportOptions& options = {});

// The decoding alone (inverse scaler, decoder, quaternions): input "encoded" float32
// [N, n_encoded] (the scaler's standardised space) -> "angles", "rotations" as above. The tests
// use it to check the decoders on chosen encodings (gimbal lock, zeros, ±180).
OnnxExport export_decode_onnx(const TrainedModel& model, const OnnxExportOptions& options = {});

// Reads model_path (the loader's checks: a truncated or corrupt file is a ParseError naming it),
// refuses an unfinished checkpoint unless options.allow_incomplete (ConfigError naming the file),
// exports, and writes out_path atomically (io/atomic_file.h). Refuses, before reading anything,
// an out_path that is the model file itself (std::filesystem::equivalent: the same file through
// another name, link or relative path). Nothing is written on any error.
OnnxExport export_onnx_file(const std::string& model_path, const std::string& out_path,
                            const OnnxExportOptions& options = {});

}  // namespace handretarget
