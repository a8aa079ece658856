#include "handretarget/io/model_plan.h"

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <map>

#include "handretarget/core/errors.h"
#include "handretarget/data/plan_steps.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/io/trained_model.h"

namespace handretarget {

PlanProgram prediction_program(const TrainedModel& m) {
  if (!m.model || !m.encoding) throw ConfigError("prediction plan: the TrainedModel has no model or encoding");
  PlanBuilder b(m.model->input_size());
  PlanValue y = m.model->lower_plan(b, b.input());
  if (!y.defined()) throw ConfigError("prediction plan: the " + m.model->kind() + " model has no plan lowering");
  if (y.rows() != 1 || y.cols() != m.model->output_size()) {
    throw std::logic_error("prediction plan: " + m.model->kind() + "'s lowering gives [" + std::to_string(y.rows()) +
                           "," + std::to_string(y.cols()) + "], its outputs are [1," +
                           std::to_string(m.model->output_size()) + "]");
  }
  if (m.outputs_are_components()) {
    if (!m.pca) throw ConfigError("prediction plan: synergy mode pca-output without a PCA");
    y = m.pca->lower_inverse_plan(b, y);
  }
  y = lower_scaler_inverse_plan(b, y, m.scaler);
  y = m.encoding->lower_decode_plan(b, y);
  return b.finish_program(y);
}

void add_plan_section(const TrainedModel& m, nlohmann::json& header, std::vector<NamedMatrix>& tensors) {
  SerializedPlan s = serialize_plan(prediction_program(m), kPlanTensorPrefix);
  header["plan"] = std::move(s.json);
  for (NamedPlanBlob& b : s.blobs) tensors.push_back({std::move(b.name), std::move(b.value)});
}

std::shared_ptr<const PlanKernel> read_plan_kernel(const std::string& kind, const PlanStepReader& step) {
  return read_data_plan_kernel(kind, step);
}

std::unique_ptr<InferencePlan> read_plan_section(const nlohmann::json& header, std::vector<NamedMatrix>& tensors,
                                                 const std::string& name, Index input_floats, Index output_floats) {
  const std::string prefix = kPlanTensorPrefix;
  std::map<std::string, const Matrix*> blobs;
  for (const NamedMatrix& t : tensors) {
    if (t.name.compare(0, prefix.size(), prefix) == 0 && !blobs.emplace(t.name, &t.value).second) {
      throw ParseError(name + ": tensor '" + t.name + "' appears twice");
    }
  }
  std::map<std::string, bool> used;
  PlanProgram program;
  try {
    if (!header.contains("plan")) throw ParseError("plan: missing (a format version 3 file holds its plan)");
    program = read_plan(
        header.at("plan"),
        [&](const std::string& blob) -> const Matrix* {
          const auto it = blobs.find(blob);
          if (it == blobs.end()) return nullptr;
          used[blob] = true;
          return it->second;
        },
        prefix, read_plan_kernel);
  } catch (const ParseError& e) {
    throw ParseError(name + ": header." + e.what());
  }
  for (const auto& [blob, matrix] : blobs) {
    (void)matrix;
    if (!used.count(blob)) throw ParseError(name + ": tensor '" + blob + "' is not read by any plan step");
  }
  if (program.input_floats != input_floats || program.output_floats() != output_floats) {
    throw ParseError(name + ": header.plan maps " + std::to_string(program.input_floats) + " inputs to " +
                     std::to_string(program.output_floats()) + " outputs; the model takes " +
                     std::to_string(input_floats) + " and the layout has " + std::to_string(output_floats) + " angles");
  }
  tensors.erase(std::remove_if(tensors.begin(), tensors.end(),
                               [&](const NamedMatrix& t) { return t.name.compare(0, prefix.size(), prefix) == 0; }),
                tensors.end());
  return make_plan(program);
}

void ignore_plan_section(std::vector<NamedMatrix>& tensors) {
  const std::string prefix = kPlanTensorPrefix;
  tensors.erase(std::remove_if(tensors.begin(), tensors.end(),
                               [&](const NamedMatrix& t) { return t.name.compare(0, prefix.size(), prefix) == 0; }),
                tensors.end());
}

TrainedModel upgrade_model_file(const std::string& in_path, const std::string& out_path) {
  require_distinct_outputs({{"--model", in_path}}, {{"--out", out_path}});
  // What every output gets (a special file or a missing directory named as such), then: upgrade
  // never replaces a file. Not following a symlink: a dangling one would be replaced too.
  check_output_file({"--out", out_path});
  std::error_code ec;
  if (std::filesystem::exists(std::filesystem::symlink_status(out_path, ec))) {
    throw ConfigError("--out " + out_path + " exists; refusing to overwrite it (remove it or choose another name)");
  }
  TrainedModel m = load_trained_model(in_path);
  if (m.format_version >= kModelFormatVersion) {
    throw ConfigError("--model " + in_path + " is already model format version " + std::to_string(m.format_version) +
                      " (with its plan section); there is nothing to upgrade");
  }
  save_trained_model(out_path, m);
  return m;
}

}  // namespace handretarget
