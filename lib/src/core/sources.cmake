# sources of the core layer: tensor + autograd, random, ops, file reads and atomic writes
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/tensor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/random.cpp
  ${CMAKE_CURRENT_LIST_DIR}/parallel.cpp
  ${CMAKE_CURRENT_LIST_DIR}/json_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/file_io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/quote.cpp
  ${CMAKE_CURRENT_LIST_DIR}/onnx_graph.cpp
  ${CMAKE_CURRENT_LIST_DIR}/paths.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/elementwise.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/matmul.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/reduce.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/norm.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/dropout.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/geometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/activation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/softmax.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/shape_ops.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops/attention.cpp
)
