# sources of the serve layer
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/hello.cpp
  ${CMAKE_CURRENT_LIST_DIR}/predictor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/glove_inputs.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pose_filter.cpp
)
