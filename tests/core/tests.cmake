target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/tensor_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/random_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/json_reader_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/gradcheck_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/transformer_ops_test.cpp
)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/geometry_ops_test.cpp)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/parallel_test.cpp)
# The data-parallel training step: shards against the whole batch (BatchNorm, dropout), run_team
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/data_parallel_test.cpp)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cpu_dispatch_test.cpp)
# BatchNorm, LayerNorm, dropout and GELU kernels of every CPU variant against double references
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cpu_norm_kernels_test.cpp)
# read_file and write_file_atomically (core/file_io.h)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/file_io_test.cpp)
# quote_excerpt (core/quote.h) and the JsonReader messages that use it
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/quote_test.cpp)
# The Windows branch of core/file_io.cpp: cross-compiled with MinGW-w64 when it is installed
# (skipped otherwise; it is not needed to build the project), and run under Wine with
# -DHANDRETARGET_WINE_TESTS=ON (off by default: a first Wine start writes ~700 MB of prefix,
# kept under the build directory, and takes half a minute).
# A cross build for Windows runs the whole suite, file_io_test.cpp included, under Wine instead.
if(NOT CMAKE_CROSSCOMPILING)
option(HANDRETARGET_WINE_TESTS "Run the Windows file_io and CPU dispatch tests under Wine (needs MinGW-w64 and wine)" OFF)
find_program(HANDRETARGET_MINGW_CXX x86_64-w64-mingw32-g++)
set(wine_arg "")
if(HANDRETARGET_WINE_TESTS)
  find_program(HANDRETARGET_WINE wine REQUIRED)
  set(wine_arg -DWINE=${HANDRETARGET_WINE})
endif()
add_test(NAME core.file_io_windows
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_BINARY_DIR}/windows-file-io
          -DMINGW=${HANDRETARGET_MINGW_CXX} ${wine_arg} -P ${CMAKE_CURRENT_LIST_DIR}/windows/run.cmake)
set_tests_properties(core.file_io_windows PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/onnx_graph_test.cpp)
# Each CPU-variant object exports exactly its entry function (tests/core/cpu/check_symbols.cmake).
# Not in sanitizer or fuzzing builds, whose objects are never shipped: clang's UBSan adds weak
# typeinfo objects of function types (_ZTIF...) to every object there. The release and Windows
# builds check the objects that ship.
get_property(_hr_variants GLOBAL PROPERTY HANDRETARGET_KERNEL_VARIANTS)
if(HANDRETARGET_SANITIZE OR HANDRETARGET_FUZZ)
  set(_hr_variants "")
endif()
foreach(variant ${_hr_variants})
  add_test(NAME core.cpu_variant_symbols.${variant}
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DOBJECT=$<TARGET_OBJECTS:handretarget_kernels_${variant}>
            -DVARIANT=${variant} -P ${CMAKE_CURRENT_LIST_DIR}/cpu/check_symbols.cmake)
endforeach()
if(NOT CMAKE_CROSSCOMPILING)
# The same dispatch as a Windows (PE) build: symbols of each variant object, and every variant
# run under Wine (skipped without MinGW-w64).
find_program(HANDRETARGET_MINGW_NM x86_64-w64-mingw32-nm)
add_test(NAME core.cpu_dispatch_windows
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_BINARY_DIR}/windows-cpu
          -DMINGW=${HANDRETARGET_MINGW_CXX} -DNM=${HANDRETARGET_MINGW_NM} -DWINE=${HANDRETARGET_WINE}
          -P ${CMAKE_CURRENT_LIST_DIR}/cpu/windows.cmake)
set_tests_properties(core.cpu_dispatch_windows PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
# utf8_path, open_file (core/paths.h): non-ASCII, backslashes, drive letters
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/paths_test.cpp)
