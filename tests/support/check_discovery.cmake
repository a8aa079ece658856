# ctest -P script: every TEST_CASE of the test program became a ctest test. A name that CMake's
# list handling breaks (an unbalanced '[' joins every later name into one test that matches
# nothing) would otherwise leave cases out of ctest while the run passes.
#   cmake -DEXE=handretarget_tests -DDIR=<its build directory> -P check_discovery.cmake
execute_process(COMMAND ${EXE} --list-test-names-only OUTPUT_VARIABLE listed)
string(REGEX REPLACE "[][;]" "" listed "${listed}")
string(REGEX MATCHALL "[^\r\n]+" names "${listed}")
list(LENGTH names n_cases)
file(GLOB discovered ${DIR}/handretarget_tests_tests-*.cmake)
if(NOT discovered)
  message(FATAL_ERROR "no handretarget_tests_tests-*.cmake in ${DIR}: the tests were not discovered")
endif()
# The newest, if an older configuration left another one.
set(newest "")
foreach(f ${discovered})
  if(newest STREQUAL "" OR f IS_NEWER_THAN newest)
    set(newest ${f})
  endif()
endforeach()
file(READ ${newest} text)
string(REGEX MATCHALL "(^|\n)add_test\\(" adds "${text}")
list(LENGTH adds n_tests)
if(NOT n_cases EQUAL n_tests)
  message(FATAL_ERROR "${EXE} lists ${n_cases} test cases but ctest has ${n_tests} of them (${newest}): "
                      "a TEST_CASE name breaks discovery")
endif()
message(STATUS "${n_cases} test cases, all registered with ctest")
