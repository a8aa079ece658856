target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/hand_layout_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/csv_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/encoding_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scaler_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/filter_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/dataset_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/split_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pipeline_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synthetic_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/real_data_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/skeleton_test.cpp
)
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/rotation_test.cpp ${CMAKE_CURRENT_LIST_DIR}/rotation_encoding_test.cpp)
