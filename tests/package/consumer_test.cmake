# Installs the build tree into a fresh prefix, then configures, builds and runs
# docs/examples/consumer against that prefix only (find_package(handretarget CONFIG)).
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DMODEL=... -DGENERATOR=...
#         -DCXX=... [-DCXX_FLAGS=...] [-DBUILD_TYPE=...] -P consumer_test.cmake
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR MODEL GENERATOR CXX)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "consumer_test.cmake: -D${v}=... is required")
  endif()
endforeach()
if(NOT DEFINED BUILD_TYPE OR BUILD_TYPE STREQUAL "")
  set(BUILD_TYPE Release)
endif()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
set(consumer_build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${prefix} ${consumer_build})

run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f include/handretarget/serve/predictor.h bin/handretarget-predict)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "the install has no ${f}")
  endif()
endforeach()
file(GLOB_RECURSE config_files ${prefix}/*/handretargetConfig.cmake ${prefix}/*/handretargetConfigVersion.cmake)
list(LENGTH config_files n_config)
if(NOT n_config EQUAL 2)
  message(FATAL_ERROR "expected handretargetConfig.cmake and its version file under ${prefix}, found: ${config_files}")
endif()
# The headers are the library's contract: none may need the private CSV parser.
file(GLOB_RECURSE headers ${prefix}/include/handretarget/*.h)
foreach(h ${headers})
  file(STRINGS ${h} fccp REGEX "#include.*(libfccp|csv\\.h>)")
  if(fccp)
    message(FATAL_ERROR "${h} includes fast-cpp-csv-parser: ${fccp}")
  endif()
endforeach()

# Only the fresh prefix (plus the system's Eigen and nlohmann_json) is visible to the consumer:
# no package registry, so a build tree registered elsewhere cannot be picked up by mistake.
run("configuring the consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/docs/examples/consumer -B ${consumer_build}
    -G ${GENERATOR} -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX}
    "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CXX_FLAGS}"
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
file(READ ${consumer_build}/CMakeCache.txt cache)
string(REGEX MATCH "handretarget_DIR:PATH=[^\n]*" found_dir "${cache}")
string(FIND "${found_dir}" "${prefix}" at)
if(NOT at GREATER -1)
  message(FATAL_ERROR "the consumer found handretarget outside the fresh prefix: ${found_dir}")
endif()
run("building the consumer" ${CMAKE_COMMAND} --build ${consumer_build})
run("running the consumer" ${consumer_build}/handretarget-consumer ${MODEL})
message("${last_output}")
if(NOT last_output MATCHES "45 angles; stream, second thread and batch agree")
  message(FATAL_ERROR "unexpected consumer output")
endif()
