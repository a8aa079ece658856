# The apps as programs: Catch2 cases in the test binary that run the real handretarget-train and
# handretarget-predict (POSIX: fork/exec).
if(NOT TARGET handretarget-train OR NOT TARGET handretarget-predict OR NOT UNIX)
  return()
endif()
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cli_files_test.cpp ${CMAKE_CURRENT_LIST_DIR}/cli_usage_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ensemble_cli_test.cpp ${CMAKE_CURRENT_LIST_DIR}/cli_special_files_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cli_results_test.cpp ${CMAKE_CURRENT_LIST_DIR}/rig_cli_test.cpp)
target_compile_definitions(handretarget_tests PRIVATE
  HANDRETARGET_CLI_TRAIN="$<TARGET_FILE:handretarget-train>"
  HANDRETARGET_CLI_PREDICT="$<TARGET_FILE:handretarget-predict>")
add_dependencies(handretarget_tests handretarget-train handretarget-predict)
