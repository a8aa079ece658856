// An inference plan as data: the step list a PlanBuilder finishes (core/inference_plan.h), which
// make_plan() runs, serialize_plan() writes as JSON plus float blobs and read_plan() reads back
// with every index, offset, size and shape checked (the model file's plan section,
// docs/model-format.md "Plan section").
//
// Buffers: buffer 0 is the plan's input (input_floats floats, never written), output_buffer the
// caller's output. Every other buffer is scratch that a runtime places as it likes (make_plan
// lets buffers whose lives do not overlap share memory). A PlanRef is a [rows, cols] block of a
// buffer: float (off + r * stride + c) for row r, column c.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/inference_plan.h"

namespace handretarget {

// The plan section's own version (inside the model file's): a runtime refuses a higher one.
inline constexpr int kPlanFormatVersion = 1;
// Read limits (a hostile file cannot make the reader allocate more).
inline constexpr std::size_t kMaxPlanSteps = 1u << 16;
inline constexpr std::size_t kMaxPlanBuffers = 1u << 16;
inline constexpr Index kMaxPlanBufferFloats = Index{1} << 28;

struct PlanRef {
  int buf = -1;  // -1: none (a dense step without residual)
  Index off = 0, stride = 0;
};

enum class PlanStepKind { dense, affine, layer_norm, add_rows, attention, copy, kernel };

struct PlanStep {
  PlanStepKind kind = PlanStepKind::copy;
  // x: the input (attention: q); y: the output (in-place steps: x itself); r: a dense step's
  // residual; k, v, scratch: attention's keys, values and its [1, keys] softmax row.
  PlanRef x, y, r, k, v, scratch;
  Index rows = 0, cols = 0;  // the block x is (dense: cols = w.cols())
  PlanAct act = PlanAct::none;
  float slope = 0.0f, eps = 0.0f;
  Index heads = 0, keys = 0;
  Matrix w;            // dense: [out, in], any affine folded in
  Eigen::VectorXf b;   // dense: out floats
  Eigen::VectorXf c0, c1;  // affine: scale, shift; layer_norm: gamma, beta; add_rows: c0 the [rows, cols] table
  std::shared_ptr<const PlanKernel> kernel;
};

struct PlanProgram {
  Index input_floats = 0;
  std::vector<Index> buffers;  // floats in each buffer; [0] = input_floats
  int output_buffer = -1;
  std::vector<PlanStep> steps;
  Index output_floats() const { return buffers.at(static_cast<std::size_t>(output_buffer)); }
};

// The runnable plan (copies the weights; the program may be dropped afterwards). Assumes a
// program that finish_program made or read_plan accepted.
std::unique_ptr<InferencePlan> make_plan(const PlanProgram& program);

struct NamedPlanBlob {
  std::string name;  // blob_prefix + step index + "." + field, e.g. "plan.3.weight"
  Matrix value;
};
struct SerializedPlan {
  nlohmann::json json;  // {"version", "input", "output_buffer", "buffers", "steps"}
  std::vector<NamedPlanBlob> blobs;
};
SerializedPlan serialize_plan(const PlanProgram& program, const std::string& blob_prefix);

// What read_plan gives a kernel reader for one step of a kind core does not know.
struct PlanStepReader {
  const nlohmann::json& step;  // the step's JSON object
  std::string where;           // e.g. "plan.steps[7]" for messages
  // The step's blob `field`: ParseError unless present with this shape.
  std::function<const Matrix&(const std::string& field, Index rows, Index cols)> blob;
};
// nullptr: a kind this reader does not know (read_plan then refuses the step naming the kind).
using PlanKernelReader = std::function<std::shared_ptr<const PlanKernel>(const std::string& kind, const PlanStepReader&)>;

// Reads and checks a serialised plan: every field's type and range, every buffer index, offset,
// stride and extent, every blob's presence and shape, that no step writes the input or reads a
// buffer before a step has written it, that a dense step's output does not overlap its inputs.
// blob(name) is the blob of that name or nullptr. ParseError naming the step index and field
// (callers prefix the file name).
PlanProgram read_plan(const nlohmann::json& plan, const std::function<const Matrix*(const std::string&)>& blob,
                      const std::string& blob_prefix, const PlanKernelReader& kernels);

}  // namespace handretarget
