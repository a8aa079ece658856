#include "handretarget/data/encoding.h"

#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"
#include "handretarget/data/euler_encoding.h"
#include "handretarget/data/rotation_encoding.h"

namespace handretarget {

namespace {

using Factory = std::unique_ptr<TargetEncoding> (*)(const HandLayout&, const nlohmann::json&);

struct Entry {
  const char* name;
  Factory make;
};

// The encoding registry. To add an encoding, add one line here (and its #include above), e.g.
//   {"rot6d", &make_rotation_encoding},
//   {"quat", &make_rotation_encoding},
// The factory gets the whole spec and must reject keys it does not know with a ConfigError.
const Entry kEncodings[] = {
    {"euler-sincos", &make_sincos_encoding},
    {"euler-raw", &make_raw_encoding},
    {"rot6d", &make_rotation_encoding},
    {"quat", &make_rotation_encoding},
};

std::string known_names() {
  std::string out;
  for (const Entry& e : kEncodings) out += std::string(out.empty() ? "" : ", ") + "'" + e.name + "'";
  return out;
}

}  // namespace

OnnxValue TargetEncoding::lower_decode_onnx(const OnnxValue&) const {
  throw ConfigError("encoding '" + name() + "' has no ONNX lowering of its decoder; it cannot be exported");
}

bool encoding_has_geodesic_loss(const std::string& encoding_name) {
  for (const Entry& e : kEncodings) {
    // The encoding answers for itself; one finger is enough to build it.
    if (encoding_name == e.name) {
      return e.make(HandLayout::from_letters("T"), {{"name", encoding_name}})->geodesic_loss() != nullptr;
    }
  }
  return false;
}

PlanValue TargetEncoding::lower_decode_plan(PlanBuilder&, const PlanValue&) const {
  throw ConfigError("encoding '" + name() + "' has no plan lowering of its decoder; its model file cannot hold a plan");
}

std::unique_ptr<TargetEncoding> make_encoding(const HandLayout& layout, const nlohmann::json& spec) {
  if (!spec.is_object()) {
    throw ConfigError("encoding: expected an object like {\"name\": \"euler-sincos\"}, got " + json_excerpt(spec));
  }
  const auto it = spec.find("name");
  if (it == spec.end() || !it->is_string()) {
    throw ConfigError("encoding: key 'name' must be a string, one of " + known_names());
  }
  const std::string name = it->get<std::string>();
  for (const Entry& e : kEncodings) {
    if (name == e.name) return e.make(layout, spec);
  }
  throw ConfigError("encoding: key 'name' is " + quote_excerpt(name) + "; known encodings are " + known_names());
}

}  // namespace handretarget
