target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/model_file_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/model_format_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/model_values_test.cpp
)
# The plan section: bit-for-bit parity with the Predictor, upgrade, the plan reader's refusals (io/model_plan.h)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/model_plan_test.cpp)
# require_distinct_outputs and the output-location checks (io/output_paths.h)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/output_paths_test.cpp)
# OUT.partial checkpoints (io/model_checkpoint.h)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/model_checkpoint_test.cpp)
