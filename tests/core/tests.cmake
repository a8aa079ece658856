target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/tensor_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ops_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/random_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/transformer_ops_test.cpp
)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/geometry_ops_test.cpp)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/parallel_test.cpp)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/paths_test.cpp)
