target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/optimizer_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/metrics_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pose_metrics_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/losses_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/end_to_end_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/epoch_loop_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synergy_training_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/suite_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/rotation_e2e_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/finetune_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/finetune_safety_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/weight_average_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/augment_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ensemble_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/lr_schedule_test.cpp
)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cpu_variants_test.cpp)
# The apps as processes (support/child_process.h): interrupted training, file names, CRLF.
if(TARGET handretarget-train AND TARGET handretarget-predict)
  target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/app_process_test.cpp)
  target_compile_definitions(handretarget_tests PRIVATE HANDRETARGET_TRAIN_BIN="$<TARGET_FILE:handretarget-train>")
  add_dependencies(handretarget_tests handretarget-train)
endif()
