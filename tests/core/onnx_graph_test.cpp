// The ONNX graph builder's protobuf writer, checked byte for byte against encodings worked out by
// hand from the protobuf wire format and onnx.proto's field numbers, and its opset checks.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/onnx_graph.h"

using namespace handretarget;

namespace {

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int v : b) s.push_back(static_cast<char>(v));
  return s;
}

}  // namespace

TEST_CASE("OnnxGraph: a one-node model is the ModelProto worked out by hand", "[core][onnx]") {
  OnnxGraph g("g");
  const OnnxValue x = g.add_input("x", OnnxType::kFloat, {OnnxDim::fixed(2)}, "");
  const OnnxValue y = x.unary("Neg");
  REQUIRE(y.name() == "Neg");
  g.add_output(y, "Neg", OnnxType::kFloat, {OnnxDim::fixed(2)}, "");
  const std::string got = g.serialize(15, {{"k", "v"}}, "p", "");

  // NodeProto: input(1) "x", output(2) "Neg", name(3) "Neg", op_type(4) "Neg": 18 bytes.
  const std::string node = bytes({0x0A, 1, 'x', 0x12, 3, 'N', 'e', 'g', 0x1A, 3, 'N', 'e', 'g', 0x22, 3, 'N', 'e', 'g'});
  // TypeProto{tensor_type(1){elem_type(1) = 1, shape(2){dim(1){dim_value(1) = 2}}}}: 10 bytes.
  const std::string type = bytes({0x0A, 8, 0x08, 1, 0x12, 4, 0x0A, 2, 0x08, 2});
  const std::string in = bytes({0x0A, 1, 'x', 0x12, 10}) + type;                 // ValueInfoProto, 15 bytes
  const std::string out = bytes({0x0A, 3, 'N', 'e', 'g', 0x12, 10}) + type;      // 17 bytes
  // GraphProto: node(1), name(2) "g", input(11: tag 0x5A), output(12: tag 0x62): 59 bytes.
  const std::string graph = bytes({0x0A, 18}) + node + bytes({0x12, 1, 'g', 0x5A, 15}) + in + bytes({0x62, 17}) + out;
  REQUIRE(graph.size() == 59);
  // ModelProto: ir_version(1) = 8 (opset 15), producer_name(2) "p", graph(7: tag 0x3A),
  // opset_import(8: tag 0x42){version(2) = 15}, metadata_props(14: tag 0x72){key "k", value "v"}.
  const std::string expected = bytes({0x08, 8, 0x12, 1, 'p', 0x3A, 59}) + graph +
                               bytes({0x42, 2, 0x10, 15, 0x72, 6, 0x0A, 1, 'k', 0x12, 1, 'v'});
  CHECK(got == expected);
}

TEST_CASE("OnnxGraph: attributes, symbolic dims, initializers and long varints", "[core][onnx]") {
  OnnxGraph g("g");
  const OnnxValue x = g.add_input("x", OnnxType::kFloat, {OnnxDim::named("N"), OnnxDim::fixed(3)}, "");
  const OnnxValue a = g.op("Softmax", {x}, {OnnxAttribute::of_int("axis", -1)});
  const OnnxValue b = g.op("LeakyRelu", {a}, {OnnxAttribute::of_float("alpha", 0.01f)});
  const OnnxValue w = g.add_floats("w", {200}, std::vector<float>(200, 1.0f));
  g.add_output(b + w.take(0, std::vector<std::int64_t>{0, 1, 2}), "y", OnnxType::kFloat,
               {OnnxDim::named("N"), OnnxDim::fixed(3)}, "");
  const std::string s = g.serialize(13, {}, "p", "");
  auto has = [&](const std::string& needle) { return s.find(needle) != std::string::npos; };
  // AttributeProto "axis": i(3) = -1 as a 10-byte two's complement varint, type(20) = INT (2).
  CHECK(has(bytes({0x0A, 4, 'a', 'x', 'i', 's', 0x18, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01,
                   0xA0, 0x01, 2})));
  // "alpha": f(2) as fixed32 little-endian 0.01f = 0x3C23D70A, type = FLOAT (1).
  CHECK(has(bytes({0x0A, 5, 'a', 'l', 'p', 'h', 'a', 0x15, 0x0A, 0xD7, 0x23, 0x3C, 0xA0, 0x01, 1})));
  // Dimension{dim_param(2) "N"}.
  CHECK(has(bytes({0x0A, 3, 0x12, 1, 'N'})));
  // TensorProto "w": dims(1) 200 (varint C8 01), data_type(2) FLOAT, name(8), raw_data(9) of
  // 800 bytes (length varint A0 06), then 1.0f = 0x3F800000 little-endian.
  CHECK(has(bytes({0x08, 0xC8, 0x01, 0x10, 1, 0x42, 1, 'w', 0x4A, 0xA0, 0x06, 0, 0, 0x80, 0x3F})));
  // The graph's output is renamed through an Identity node.
  CHECK(g.operator_counts().at("Identity") == 1);
  CHECK(g.operator_counts().at("Gather") == 1);
}

TEST_CASE("OnnxGraph: opsets outside the graph's range are refused, naming the operator", "[core][onnx]") {
  OnnxGraph g("g");
  const OnnxValue x = g.add_input("x", OnnxType::kFloat, {OnnxDim::fixed(4)}, "");
  const OnnxValue c = g.op("Clip", {x, g.scalar(0.0f), g.scalar(1.0f)});
  g.add_output(c.mean_last(), "y", OnnxType::kFloat, {OnnxDim::fixed(1)}, "");
  const OnnxGraph::OpsetRange r = g.opset_range();
  CHECK(r.lowest == 11);
  CHECK(r.highest == 17);
  CHECK_NOTHROW(g.serialize(11, {}, "p", ""));
  CHECK_NOTHROW(g.serialize(17, {}, "p", ""));
  CHECK_THROWS_WITH(g.serialize(10, {}, "p", ""), Catch::Contains("opset 10") && Catch::Contains("Clip") &&
                                                       Catch::Contains("needs opset 11"));
  CHECK_THROWS_WITH(g.serialize(18, {}, "p", ""), Catch::Contains("opset 18") && Catch::Contains("ReduceMean"));
  CHECK_THROWS_AS(g.serialize(18, {}, "p", ""), ConfigError);
}

TEST_CASE("OnnxGraph: unknown operators, foreign values and taken names are errors", "[core][onnx]") {
  OnnxGraph g("g"), other("other");
  const OnnxValue x = g.add_input("x", OnnxType::kFloat, {OnnxDim::fixed(4)}, "");
  CHECK_THROWS_WITH(g.op("LayerNormalization", {x}), Catch::Contains("not in the operator table"));
  CHECK_THROWS_WITH(other.op("Neg", {x}), Catch::Contains("another graph"));
  CHECK_THROWS_AS(g.add_input("x", OnnxType::kFloat, {}, ""), ConfigError);
  CHECK_THROWS_WITH(OnnxGraph("empty").serialize(15, {}, "p", ""), Catch::Contains("no outputs"));
}

TEST_CASE("OnnxGraph: scopes name nodes and keep names unique, scalars are shared", "[core][onnx]") {
  OnnxGraph g("g");
  const OnnxValue x = g.add_input("x", OnnxType::kFloat, {OnnxDim::fixed(4)}, "");
  OnnxValue a, b;
  {
    OnnxGraph::Scope s(g, "fc0");
    a = x * 2.0f;
    b = x * 2.0f;
  }
  CHECK(a.name() == "fc0/Mul");
  CHECK(b.name() == "fc0/Mul_2");
  g.add_output(a + b, "y", OnnxType::kFloat, {OnnxDim::fixed(4)}, "");
  // One shared constant for both uses, outside the scope.
  const std::string s = g.serialize(15, {}, "p", "");
  std::size_t count = 0;
  for (std::size_t at = s.find("const/2"); at != std::string::npos; at = s.find("const/2", at + 1)) ++count;
  CHECK(count == 3);  // the initializer's name and the two Mul inputs
}
