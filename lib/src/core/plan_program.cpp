#include "handretarget/core/plan_program.h"

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"

namespace handretarget {

namespace {

// The total floats of a plan's buffers a reader accepts: a plan needs a few thousand (one
// sample's activations), so a hostile file cannot make a runtime allocate more than 64 MiB.
constexpr Index kMaxPlanTotalFloats = Index{1} << 24;

const char* act_name(PlanAct a) {
  switch (a) {
    case PlanAct::none: return "none";
    case PlanAct::leaky_relu: return "leaky_relu";
    case PlanAct::gelu: return "gelu";
  }
  return "none";
}


nlohmann::json ref_json(const PlanRef& r) { return nlohmann::json::array({r.buf, r.off, r.stride}); }

Matrix row_matrix(const Eigen::VectorXf& v) { return Matrix(v.transpose()); }

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw ParseError(where + ": " + what); }

}  // namespace

SerializedPlan serialize_plan(const PlanProgram& p, const std::string& blob_prefix) {
  SerializedPlan out;
  nlohmann::json steps = nlohmann::json::array();
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    const PlanStep& s = p.steps[i];
    const std::string blob = blob_prefix + std::to_string(i) + ".";
    auto add_blob = [&](const char* field, Matrix m) { out.blobs.push_back({blob + field, std::move(m)}); };
    nlohmann::json j;
    switch (s.kind) {
      case PlanStepKind::dense:
        j = {{"kind", "dense"}, {"x", ref_json(s.x)}, {"y", ref_json(s.y)}, {"rows", s.rows},
             {"act", act_name(s.act)}, {"slope", static_cast<double>(s.slope)}};
        if (s.r.buf >= 0) j["residual"] = ref_json(s.r);
        add_blob("weight", s.w);
        add_blob("bias", row_matrix(s.b));
        break;
      case PlanStepKind::affine:
        j = {{"kind", "affine"}, {"x", ref_json(s.x)}, {"y", ref_json(s.y)}, {"rows", s.rows}, {"cols", s.cols}};
        add_blob("scale", row_matrix(s.c0));
        add_blob("shift", row_matrix(s.c1));
        break;
      case PlanStepKind::layer_norm:
        j = {{"kind", "layer_norm"}, {"x", ref_json(s.x)}, {"rows", s.rows}, {"cols", s.cols},
             {"eps", static_cast<double>(s.eps)}};
        add_blob("gamma", row_matrix(s.c0));
        add_blob("beta", row_matrix(s.c1));
        break;
      case PlanStepKind::add_rows: {
        j = {{"kind", "add_rows"}, {"x", ref_json(s.x)}, {"rows", s.rows}, {"cols", s.cols}};
        Matrix table = Eigen::Map<const Matrix>(s.c0.data(), s.rows, s.cols);
        add_blob("table", std::move(table));
        break;
      }
      case PlanStepKind::attention:
        j = {{"kind", "attention"}, {"q", ref_json(s.x)}, {"k", ref_json(s.k)}, {"v", ref_json(s.v)},
             {"y", ref_json(s.y)}, {"scratch", ref_json(s.scratch)}, {"rows", s.rows}, {"keys", s.keys},
             {"cols", s.cols}, {"heads", s.heads}};
        break;
      case PlanStepKind::copy:
        j = {{"kind", "copy"}, {"x", ref_json(s.x)}, {"y", ref_json(s.y)}, {"rows", s.rows}, {"cols", s.cols}};
        break;
      case PlanStepKind::kernel: {
        j = s.kernel->fields();
        j["kind"] = s.kernel->kind();
        j["x"] = ref_json(s.x);
        j["y"] = ref_json(s.y);
        for (PlanBlob& b : s.kernel->blobs()) add_blob(b.field.c_str(), std::move(b.value));
        break;
      }
    }
    steps.push_back(std::move(j));
  }
  out.json = {{"version", kPlanFormatVersion}, {"input", p.input_floats}, {"buffers", p.buffers},
              {"output_buffer", p.output_buffer}, {"steps", std::move(steps)}};
  return out;
}

namespace {

// An integer field in [lo, hi].
Index int_field(const nlohmann::json& obj, const char* key, Index lo, Index hi, const std::string& where) {
  if (!obj.contains(key)) bad(where, "missing field '" + std::string(key) + "'");
  const nlohmann::json& v = obj.at(key);
  if (!v.is_number_integer()) bad(where + "." + key, "expected an integer, got " + json_excerpt(v));
  const long long n = v.get<long long>();
  if (n < lo || n > hi) {
    bad(where + "." + key, std::to_string(n) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<Index>(n);
}

float float_field(const nlohmann::json& obj, const char* key, const std::string& where) {
  if (!obj.contains(key)) bad(where, "missing field '" + std::string(key) + "'");
  const nlohmann::json& v = obj.at(key);
  if (!v.is_number()) bad(where + "." + key, "expected a number, got " + json_excerpt(v));
  const double d = v.get<double>();
  if (!std::isfinite(d) || std::fabs(d) > static_cast<double>(std::numeric_limits<float>::max())) {
    bad(where + "." + key, json_excerpt(v) + " is not a finite float32");
  }
  return static_cast<float>(d);
}

struct Reader {
  const PlanProgram& p;
  std::vector<bool> written;

  // A [rows, cols] block of a buffer: [buf, off, stride], in bounds.
  PlanRef ref(const nlohmann::json& step, const char* key, Index rows, Index cols, const std::string& where) const {
    const std::string at = where + "." + key;
    if (!step.contains(key)) bad(where, std::string("missing field '") + key + "'");
    const nlohmann::json& j = step.at(key);
    if (!j.is_array() || j.size() != 3) bad(at, "expected [buffer, offset, stride], got " + json_excerpt(j));
    for (const nlohmann::json& e : j) {
      if (!e.is_number_integer()) bad(at, "expected [buffer, offset, stride] integers, got " + json_excerpt(j));
    }
    const long long buf = j[0].get<long long>(), off = j[1].get<long long>(), stride = j[2].get<long long>();
    if (buf < 0 || buf >= static_cast<long long>(p.buffers.size())) {
      bad(at, "buffer " + std::to_string(buf) + " does not exist (the plan has " + std::to_string(p.buffers.size()) +
                  " buffers)");
    }
    const Index size = p.buffers[static_cast<std::size_t>(buf)];
    if (off < 0 || off > size || stride < cols || stride > size) {
      bad(at, "offset " + std::to_string(off) + " or stride " + std::to_string(stride) + " out of range for a [" +
                  std::to_string(rows) + "," + std::to_string(cols) + "] block of buffer " + std::to_string(buf) +
                  " (" + std::to_string(size) + " floats)");
    }
    // rows, cols and stride are each at most kMaxPlanTotalFloats: no overflow in 64 bits.
    const Index end = static_cast<Index>(off) + (rows - 1) * static_cast<Index>(stride) + cols;
    if (end > size) {
      bad(at, "a [" + std::to_string(rows) + "," + std::to_string(cols) + "] block at offset " + std::to_string(off) +
                  " with stride " + std::to_string(stride) + " ends at float " + std::to_string(end) + ", past buffer " +
                  std::to_string(buf) + " (" + std::to_string(size) + " floats)");
    }
    return PlanRef{static_cast<int>(buf), static_cast<Index>(off), static_cast<Index>(stride)};
  }
  void reads(const PlanRef& r, const char* key, const std::string& where) const {
    if (!written[static_cast<std::size_t>(r.buf)]) {
      bad(where + "." + key, "reads buffer " + std::to_string(r.buf) + " before any step has written it");
    }
  }
  void writes(const PlanRef& r, const char* key, const std::string& where) {
    if (r.buf == 0) bad(where + "." + key, "writes buffer 0, the plan's input");
    written[static_cast<std::size_t>(r.buf)] = true;
  }
};

void distinct(const PlanRef& out, const char* out_key, std::initializer_list<std::pair<const PlanRef*, const char*>> ins,
              const std::string& where) {
  for (const auto& [r, key] : ins) {
    if (r->buf >= 0 && r->buf == out.buf) {
      bad(where + "." + out_key, "is buffer " + std::to_string(out.buf) + ", which the step also reads as '" + key +
                                     "': the output must be a buffer of its own");
    }
  }
}

}  // namespace

PlanProgram read_plan(const nlohmann::json& plan, const std::function<const Matrix*(const std::string&)>& blob,
                      const std::string& blob_prefix, const PlanKernelReader& kernels) {
  const std::string top = "plan";
  if (!plan.is_object()) bad(top, "expected an object, got " + json_excerpt(plan));
  const Index version = int_field(plan, "version", 0, std::numeric_limits<int>::max(), top);
  if (version != kPlanFormatVersion) {
    bad(top + ".version", std::to_string(version) + ", this build reads plan version " +
                              std::to_string(kPlanFormatVersion) +
                              (version > kPlanFormatVersion ? " (written by a newer handretarget?)" : ""));
  }
  PlanProgram p;
  p.input_floats = int_field(plan, "input", 1, kMaxPlanTotalFloats, top);
  if (!plan.contains("buffers") || !plan.at("buffers").is_array()) bad(top, "missing array 'buffers'");
  const nlohmann::json& buffers = plan.at("buffers");
  if (buffers.size() < 2 || buffers.size() > kMaxPlanBuffers) {
    bad(top + ".buffers", std::to_string(buffers.size()) + " buffers, expected 2 to " + std::to_string(kMaxPlanBuffers));
  }
  Index total = 0;
  for (std::size_t b = 0; b < buffers.size(); ++b) {
    const std::string at = top + ".buffers[" + std::to_string(b) + "]";
    if (!buffers[b].is_number_integer()) bad(at, "expected an integer, got " + json_excerpt(buffers[b]));
    const long long n = buffers[b].get<long long>();
    if (n < 1 || n > kMaxPlanTotalFloats || total + n > kMaxPlanTotalFloats) {
      bad(at, std::to_string(n) + " floats: each buffer needs 1 or more and all together at most " +
                  std::to_string(kMaxPlanTotalFloats));
    }
    total += static_cast<Index>(n);
    p.buffers.push_back(static_cast<Index>(n));
  }
  if (p.buffers[0] != p.input_floats) {
    bad(top + ".buffers[0]", std::to_string(p.buffers[0]) + " floats, but the input has " + std::to_string(p.input_floats));
  }
  p.output_buffer = static_cast<int>(int_field(plan, "output_buffer", 1, static_cast<Index>(p.buffers.size()) - 1, top));
  if (!plan.contains("steps") || !plan.at("steps").is_array()) bad(top, "missing array 'steps'");
  const nlohmann::json& steps = plan.at("steps");
  if (steps.empty() || steps.size() > kMaxPlanSteps) {
    bad(top + ".steps", std::to_string(steps.size()) + " steps, expected 1 to " + std::to_string(kMaxPlanSteps));
  }
  Reader rd{p, std::vector<bool>(p.buffers.size(), false)};
  rd.written[0] = true;
  constexpr Index kMax = kMaxPlanTotalFloats;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const nlohmann::json& j = steps[i];
    const std::string where = top + ".steps[" + std::to_string(i) + "]";
    if (!j.is_object()) bad(where, "expected an object, got " + json_excerpt(j));
    if (!j.contains("kind") || !j.at("kind").is_string()) bad(where, "missing string field 'kind'");
    const std::string kind = j.at("kind").get<std::string>();
    const std::string blob_base = blob_prefix + std::to_string(i) + ".";
    auto get_blob = [&](const std::string& field, Index rows, Index cols) -> const Matrix& {
      const std::string name = blob_base + field;
      const Matrix* m = blob(name);
      if (m == nullptr) bad(where, "missing tensor '" + name + "'");
      if (m->rows() != rows || m->cols() != cols) {
        bad(where, "tensor '" + name + "' is [" + std::to_string(m->rows()) + "," + std::to_string(m->cols()) +
                       "], the step needs [" + std::to_string(rows) + "," + std::to_string(cols) + "]");
      }
      return *m;
    };
    auto vec = [](const Matrix& m) { return Eigen::VectorXf(Eigen::Map<const Eigen::VectorXf>(m.data(), m.size())); };
    PlanStep s;
    if (kind == "dense") {
      s.kind = PlanStepKind::dense;
      s.rows = int_field(j, "rows", 1, kMax, where);
      const std::string wname = blob_base + "weight";
      const Matrix* w = blob(wname);
      if (w == nullptr) bad(where, "missing tensor '" + wname + "'");
      if (w->rows() < 1 || w->cols() < 1) bad(where, "tensor '" + wname + "' is empty");
      s.cols = w->cols();
      const Index out = w->rows();
      s.x = rd.ref(j, "x", s.rows, s.cols, where);
      rd.reads(s.x, "x", where);
      if (j.contains("residual")) {
        s.r = rd.ref(j, "residual", s.rows, out, where);
        rd.reads(s.r, "residual", where);
      }
      s.y = rd.ref(j, "y", s.rows, out, where);
      distinct(s.y, "y", {{&s.x, "x"}, {&s.r, "residual"}}, where);
      rd.writes(s.y, "y", where);
      if (!j.contains("act") || !j.at("act").is_string()) bad(where, "missing string field 'act'");
      const std::string act = j.at("act").get<std::string>();
      if (act == "none") s.act = PlanAct::none;
      else if (act == "leaky_relu") s.act = PlanAct::leaky_relu;
      else if (act == "gelu") s.act = PlanAct::gelu;
      else bad(where + ".act", json_excerpt(j.at("act")) + " is not one of none, leaky_relu, gelu");
      s.slope = float_field(j, "slope", where);
      s.w = *w;
      s.b = vec(get_blob("bias", 1, out));
    } else if (kind == "affine" || kind == "copy") {
      s.kind = kind == "affine" ? PlanStepKind::affine : PlanStepKind::copy;
      s.rows = int_field(j, "rows", 1, kMax, where);
      s.cols = int_field(j, "cols", 1, kMax, where);
      s.x = rd.ref(j, "x", s.rows, s.cols, where);
      rd.reads(s.x, "x", where);
      s.y = rd.ref(j, "y", s.rows, s.cols, where);
      distinct(s.y, "y", {{&s.x, "x"}}, where);
      rd.writes(s.y, "y", where);
      if (s.kind == PlanStepKind::affine) {
        s.c0 = vec(get_blob("scale", 1, s.cols));
        s.c1 = vec(get_blob("shift", 1, s.cols));
      }
    } else if (kind == "layer_norm" || kind == "add_rows") {
      s.kind = kind == "layer_norm" ? PlanStepKind::layer_norm : PlanStepKind::add_rows;
      s.rows = int_field(j, "rows", 1, kMax, where);
      s.cols = int_field(j, "cols", 1, kMax, where);
      s.x = rd.ref(j, "x", s.rows, s.cols, where);
      if (s.rows > 1 && s.x.stride != s.cols) {
        bad(where + ".x", "an in-place step needs contiguous rows (stride " + std::to_string(s.x.stride) +
                              ", cols " + std::to_string(s.cols) + ")");
      }
      rd.reads(s.x, "x", where);
      rd.writes(s.x, "x", where);
      s.y = s.x;
      if (s.kind == PlanStepKind::layer_norm) {
        s.eps = float_field(j, "eps", where);
        if (!(s.eps > 0.0f)) bad(where + ".eps", json_excerpt(j.at("eps")) + " must be > 0");
        s.c0 = vec(get_blob("gamma", 1, s.cols));
        s.c1 = vec(get_blob("beta", 1, s.cols));
      } else {
        const Matrix& t = get_blob("table", s.rows, s.cols);
        s.c0 = vec(t);
      }
    } else if (kind == "attention") {
      s.kind = PlanStepKind::attention;
      s.rows = int_field(j, "rows", 1, kMax, where);
      s.keys = int_field(j, "keys", 1, kMax, where);
      s.cols = int_field(j, "cols", 1, kMax, where);
      s.heads = int_field(j, "heads", 1, s.cols, where);
      if (s.cols % s.heads != 0) {
        bad(where + ".heads", std::to_string(s.heads) + " does not divide cols " + std::to_string(s.cols));
      }
      s.x = rd.ref(j, "q", s.rows, s.cols, where);
      s.k = rd.ref(j, "k", s.keys, s.cols, where);
      s.v = rd.ref(j, "v", s.keys, s.cols, where);
      for (const auto& [r, key] : {std::pair{&s.x, "q"}, std::pair{&s.k, "k"}, std::pair{&s.v, "v"}}) rd.reads(*r, key, where);
      s.y = rd.ref(j, "y", s.rows, s.cols, where);
      s.scratch = rd.ref(j, "scratch", 1, s.keys, where);
      distinct(s.y, "y", {{&s.x, "q"}, {&s.k, "k"}, {&s.v, "v"}, {&s.scratch, "scratch"}}, where);
      distinct(s.scratch, "scratch", {{&s.x, "q"}, {&s.k, "k"}, {&s.v, "v"}}, where);
      rd.writes(s.y, "y", where);
      rd.writes(s.scratch, "scratch", where);
    } else {
      s.kind = PlanStepKind::kernel;
      const PlanStepReader step_reader{j, where, get_blob};
      s.kernel = kernels ? kernels(kind, step_reader) : nullptr;
      if (!s.kernel) bad(where + ".kind", json_excerpt(j.at("kind")) + " is not a step kind this build knows");
      s.rows = 1;
      s.cols = s.kernel->input_floats();
      s.x = rd.ref(j, "x", 1, s.cols, where);
      rd.reads(s.x, "x", where);
      s.y = rd.ref(j, "y", 1, s.kernel->output_floats(), where);
      distinct(s.y, "y", {{&s.x, "x"}}, where);
      rd.writes(s.y, "y", where);
    }
    p.steps.push_back(std::move(s));
  }
  if (!rd.written[static_cast<std::size_t>(p.output_buffer)]) {
    bad(top + ".output_buffer", "no step writes buffer " + std::to_string(p.output_buffer));
  }
  return p;
}

}  // namespace handretarget
