# sources of the core layer: tensor + autograd, random, ops, file reads and atomic writes, SHA-256
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/tensor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/random.cpp
  ${CMAKE_CURRENT_LIST_DIR}/parallel.cpp
  ${CMAKE_CURRENT_LIST_DIR}/data_parallel.cpp
  ${CMAKE_CURRENT_LIST_DIR}/json_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/file_io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/new_file.cpp
  ${CMAKE_CURRENT_LIST_DIR}/sha256.cpp
  ${CMAKE_CURRENT_LIST_DIR}/quote.cpp
  ${CMAKE_CURRENT_LIST_DIR}/onnx_graph.cpp
  ${CMAKE_CURRENT_LIST_DIR}/inference_plan.cpp
  ${CMAKE_CURRENT_LIST_DIR}/plan_program.cpp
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

# Runtime CPU dispatch (core/cpu/): the hot kernels compiled once per instruction set, each as
# its own object library so that no flag leaks into other code and tests/core can check each
# object's exported symbols (core/cpu/kernels.h says why only one entry may be exported).
target_sources(handretarget PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cpu/dispatch.cpp)
set(HANDRETARGET_KERNEL_VARIANTS baseline)
set(_hr_kernel_flags_baseline "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(HANDRETARGET_KERNEL_VARIANTS baseline avx2 avx512)
  target_compile_definitions(handretarget PRIVATE HANDRETARGET_X86_VARIANTS)
  # Explicit levels, so a native build (or CXXFLAGS with -march) does not widen the baseline.
  set(_hr_kernel_flags_baseline -march=x86-64 -mtune=generic)
  set(_hr_kernel_flags_avx2 -march=x86-64-v3 -mtune=generic)
  set(_hr_kernel_flags_avx512 -march=x86-64-v4 -mtune=generic -mprefer-vector-width=512)
  if(WIN32)
    # Windows x64 aligns the stack to 16 bytes only; GCC assumes more for spilled ymm/zmm
    # registers (GCC bug 54412), so let the assembler turn aligned moves into unaligned ones.
    list(APPEND _hr_kernel_flags_avx2 -Wa,-muse-unaligned-vector-move)
    list(APPEND _hr_kernel_flags_avx512 -Wa,-muse-unaligned-vector-move)
  endif()
endif()
set_property(GLOBAL PROPERTY HANDRETARGET_KERNEL_VARIANTS ${HANDRETARGET_KERNEL_VARIANTS})
set(_hr_kernel_index 0)
foreach(variant ${HANDRETARGET_KERNEL_VARIANTS})
  add_library(handretarget_kernels_${variant} OBJECT ${CMAKE_CURRENT_LIST_DIR}/cpu/kernels_variant.cpp)
  target_compile_definitions(handretarget_kernels_${variant} PRIVATE HANDRETARGET_KERNEL_VARIANT=${_hr_kernel_index})
  # -fno-math-errno: Adam's square root vectorises. -ffp-contract=fast: multiply-adds fuse on
  # the FMA variants whatever the language mode.
  target_compile_options(handretarget_kernels_${variant} PRIVATE ${_hr_kernel_flags_${variant}}
                         -fno-math-errno -ffp-contract=fast -fvisibility=hidden)
  target_compile_features(handretarget_kernels_${variant} PRIVATE cxx_std_20)
  target_link_libraries(handretarget_kernels_${variant} PRIVATE $<BUILD_INTERFACE:handretarget_warnings>)
  set_target_properties(handretarget_kernels_${variant} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_sources(handretarget PRIVATE $<TARGET_OBJECTS:handretarget_kernels_${variant}>)
  math(EXPR _hr_kernel_index "${_hr_kernel_index} + 1")
endforeach()
