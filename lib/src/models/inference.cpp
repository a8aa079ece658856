#include "handretarget/models/inference.h"

#include <cstring>
#include <stdexcept>

namespace handretarget {

namespace {

// Fallback: Model::forward under NoGradGuard. Eval-mode forward passes do not mutate the model,
// so sharing it between threads is safe; every call allocates its intermediate tensors.
class GenericPlan : public InferencePlan {
 public:
  explicit GenericPlan(const Model& m) : model_(const_cast<Model&>(m)) {}
  Index input_size() const override { return model_.input_size(); }
  Index output_size() const override { return model_.output_size(); }
  std::unique_ptr<Workspace> make_workspace() const override { return std::make_unique<Workspace>(); }
  void run(const float* x, float* y, Workspace&) const override {
    NoGradGuard no_grad;
    Matrix in(1, input_size());
    std::memcpy(in.data(), x, sizeof(float) * static_cast<std::size_t>(input_size()));
    const Tensor out = model_.forward(Tensor(std::move(in)));
    std::memcpy(y, out.value().data(), sizeof(float) * static_cast<std::size_t>(output_size()));
  }

 private:
  Model& model_;
};

}  // namespace

std::unique_ptr<InferencePlan> compile_inference(const Model& model) {
  PlanBuilder b(model.input_size());
  const PlanValue y = model.lower_plan(b, b.input());
  if (!y.defined()) return std::make_unique<GenericPlan>(model);
  if (y.rows() != 1 || y.cols() != model.output_size()) {
    throw std::logic_error("compile_inference: " + model.kind() + "'s lowering gives [" +
                           std::to_string(y.rows()) + "," + std::to_string(y.cols()) +
                           "], its outputs are [1," + std::to_string(model.output_size()) + "]");
  }
  return b.finish(y);
}

std::unique_ptr<InferencePlan> compile_generic_inference(const Model& model) {
  return std::make_unique<GenericPlan>(model);
}

}  // namespace handretarget
