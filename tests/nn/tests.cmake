target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/module_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/linear_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/batch_norm_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/dropout_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/layer_norm_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/attention_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/transformer_layer_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/lowering_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/sequential_test.cpp
)
