# tests of the serve layer (protocol, predictor) and of the handretarget-predict server process
target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/protocol_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/hello_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/predictor_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/alloc_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/glove_inputs_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pose_filter_test.cpp
)
# The server tests run the real binary (support/child_process.h); they need the apps.
if(TARGET handretarget-predict)
  target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/server_test.cpp
                                            ${CMAKE_CURRENT_LIST_DIR}/server_v2_test.cpp
                                            ${CMAKE_CURRENT_LIST_DIR}/server_record_test.cpp)
  if(UNIX)
    target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/view_server_test.cpp)
  endif()
  target_compile_definitions(handretarget_tests PRIVATE
    HANDRETARGET_PREDICT_BIN="$<TARGET_FILE:handretarget-predict>"
    HANDRETARGET_LOADGEN_BIN="$<TARGET_FILE:handretarget-loadgen>")
  add_dependencies(handretarget_tests handretarget-predict handretarget-loadgen)
endif()
