if(CMAKE_CROSSCOMPILING)
  # Catch2 from the build machine's headers (cmake/host_headers.cmake), with its main() built for
  # the target.
  add_library(handretarget_catch2_main STATIC support/catch2_main.cpp)
  target_include_directories(handretarget_catch2_main SYSTEM PUBLIC ${HANDRETARGET_HOST_INCLUDE})
  add_library(Catch2::Catch2WithMain ALIAS handretarget_catch2_main)
  list(APPEND CMAKE_MODULE_PATH /usr/lib/cmake/Catch2)
else()
  find_package(Catch2 2 REQUIRED)
endif()
include(Catch)

add_executable(handretarget_tests)
target_include_directories(handretarget_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Each layer lists its test files in tests/<layer>/tests.cmake.
include(${PROJECT_SOURCE_DIR}/lib/layers.cmake)
foreach(layer ${HANDRETARGET_LAYERS} fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/tests.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${layer}/tests.cmake)
  endif()
endforeach()
target_link_libraries(handretarget_tests PRIVATE handretarget::handretarget Catch2::Catch2WithMain
                      handretarget_warnings handretarget_tuning)
# Parsing these three headers costs each test file about 2 CPU s (clang 14 with the sanitizers:
# tests/core/tensor_test.cpp 3.7 -> 1.9 s, ops_test.cpp 11.8 -> 9.6 s; MinGW: tensor_test 3.2 ->
# 1.8 s); precompiled, they are parsed once per build (5.6 s with clang, 12 s with MinGW).
if(HANDRETARGET_PCH)
  target_precompile_headers(handretarget_tests PRIVATE <catch2/catch.hpp> <Eigen/Dense> <nlohmann/json.hpp>)
endif()
# Running the apps as child processes (server tests, interrupted training): one file per system.
if(WIN32)
  target_sources(handretarget_tests PRIVATE support/child_process_windows.cpp)
  target_compile_definitions(handretarget_tests PRIVATE _WIN32_WINNT=0x0A00 WIN32_LEAN_AND_MEAN NOMINMAX)
  target_link_libraries(handretarget_tests PRIVATE ws2_32 psapi)
else()
  target_sources(handretarget_tests PRIVATE support/child_process_posix.cpp)
endif()
# Tests find the real recordings (if present) and the project's own files through these.
target_compile_definitions(handretarget_tests PRIVATE
  HANDRETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HANDRETARGET_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/glove")
catch_discover_tests(handretarget_tests
  PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")

foreach(extra apps package unity onnx layering viewer scripts windows rigs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${extra}/tests.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${extra}/tests.cmake)
  endif()
endforeach()

# all (default): every test file; platform: only those of tests/windows/platform_tests.cmake.
set(HANDRETARGET_TEST_SET all CACHE STRING "Test files to build into handretarget_tests: all or platform")
set_property(CACHE HANDRETARGET_TEST_SET PROPERTY STRINGS all platform)
if(HANDRETARGET_TEST_SET STREQUAL "platform")
  include(${CMAKE_CURRENT_SOURCE_DIR}/windows/platform_tests.cmake)
  get_target_property(_hr_all_tests handretarget_tests SOURCES)
  set(_hr_kept "")
  foreach(src ${_hr_all_tests})
    get_filename_component(abs ${src} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${abs})
    if(rel MATCHES "^support/")
      list(APPEND _hr_kept ${src})
    elseif(rel IN_LIST HANDRETARGET_PLATFORM_TESTS)
      list(APPEND _hr_kept ${src})
      list(REMOVE_ITEM HANDRETARGET_PLATFORM_TESTS ${rel})
    endif()
  endforeach()
  # What is left was not added for this system (the POSIX-only app tests on Windows); a name
  # that is no file at all is a mistake in the list.
  foreach(rel ${HANDRETARGET_PLATFORM_TESTS})
    if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${rel})
      message(FATAL_ERROR "tests/windows/platform_tests.cmake names ${rel}, which does not exist")
    endif()
  endforeach()
  set_property(TARGET handretarget_tests PROPERTY SOURCES ${_hr_kept})
elseif(NOT HANDRETARGET_TEST_SET STREQUAL "all")
  message(FATAL_ERROR "HANDRETARGET_TEST_SET is '${HANDRETARGET_TEST_SET}': it must be all or platform")
endif()

# ctest splits a discovered test's name at ';': a TEST_CASE named "a; b" would become a test
# "a" that runs no case and passes. A '[' or ']' is a CMake list bracket: one left open (a name
# with "[0, 1)") joins every later test into one name that matches no case. Refuse such names
# here, naming the file.
get_target_property(_hr_test_sources handretarget_tests SOURCES)
foreach(src ${_hr_test_sources})
  get_filename_component(abs ${src} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  file(STRINGS ${abs} _hr_bad REGEX "TEST_CASE\\(\"[^\"]*[][;]")
  if(_hr_bad)
    message(FATAL_ERROR "${abs}: a TEST_CASE name contains ';', '[' or ']', which break ctest's test names: ${_hr_bad}")
  endif()
endforeach()
# Every case reached ctest (the cross build's program would need the emulator to list its cases;
# the Linux builds check the same sources).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME tests.discovery_complete
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:handretarget_tests> -DDIR=${CMAKE_CURRENT_BINARY_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_discovery.cmake)
endif()
