target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/model_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/fcnn_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/transformer_test.cpp
)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/inference_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/legacy_plans.cpp)
# The kernel tests and the old plans include the library's private inference headers
# (lib/src/core/inference_*.h).
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/inference_matvec_test.cpp)
target_include_directories(handretarget_tests PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
