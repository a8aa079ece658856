find_package(Catch2 2 REQUIRED)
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
# Tests find the real recordings (if present) and the project's own files through these.
target_compile_definitions(handretarget_tests PRIVATE
  HANDRETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HANDRETARGET_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/glove")
catch_discover_tests(handretarget_tests
  PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")

foreach(extra apps package unity onnx layering viewer scripts)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${extra}/tests.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${extra}/tests.cmake)
  endif()
endforeach()
