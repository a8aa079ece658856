// The model file's plan section (docs/model-format.md, "Plan section"): the whole prediction of
// a TrainedModel (the network as it lowers itself, the inverse PCA in synergy mode pca-output,
// the scaler's inverse and the encoding's decode) as one serialised step list, so a runtime
// needs to know the step kinds only, not architectures or encodings. Its answer for a window of
// 4 * context inputs is the n_angles degrees Predictor::Stream::predict_window computes before
// its finite guard, bit for bit (tests/io/model_plan_test.cpp).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/plan_program.h"
#include "handretarget/io/model_file.h"

namespace handretarget {

struct TrainedModel;  // io/trained_model.h

// Tensor names of the plan section start with this: "plan.<step>.<field>".
inline constexpr const char* kPlanTensorPrefix = "plan.";

// The prediction as a plan program. ConfigError for a model or encoding with no plan lowering.
PlanProgram prediction_program(const TrainedModel& m);
// Adds the plan section to a header and tensor list being written.
void add_plan_section(const TrainedModel& m, nlohmann::json& header, std::vector<NamedMatrix>& tensors);
// Reads and checks the plan section of a parsed file (header.plan and the "plan." tensors,
// which it removes from tensors): ParseError starting with name and naming the step and field,
// e.g. "m.hrm: header.plan.steps[3].x: buffer 9 does not exist". The plan must map
// input_floats to output_floats.
std::unique_ptr<InferencePlan> read_plan_section(const nlohmann::json& header, std::vector<NamedMatrix>& tensors,
                                                 const std::string& name, Index input_floats, Index output_floats);
// `handretarget-predict upgrade`: reads the model file in_path of an older format version (1 or
// 2), lowers its plan and writes it to out_path in the current version, atomically. Refuses,
// before writing anything, an out_path that exists, is in_path or cannot be written (the
// io/output_paths checks) and a file already of the current version (ConfigError naming the
// option); ParseError for a file that does not load. Returns the file as written.
TrainedModel upgrade_model_file(const std::string& in_path, const std::string& out_path);

// Versions 1 and 2 have no plan section: a "plan" header key and "plan." tensors in such a file (a
// version-3 file relabelled by a tool) are ignored, as the C# runtime ignores them. Removes the
// tensors.
void ignore_plan_section(std::vector<NamedMatrix>& tensors);

// The step kinds above core this build knows (data/plan_steps.h).
std::shared_ptr<const PlanKernel> read_plan_kernel(const std::string& kind, const PlanStepReader& step);

}  // namespace handretarget
