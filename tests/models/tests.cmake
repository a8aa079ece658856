target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/transformer_test.cpp
)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/inference_test.cpp)
