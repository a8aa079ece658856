# sources of the data layer: layout, CSV, encodings, scaler, filter, windows, splits, the row pipeline, synthetic data
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/hand_layout.cpp
  ${CMAKE_CURRENT_LIST_DIR}/csv.cpp
  ${CMAKE_CURRENT_LIST_DIR}/encoding.cpp
  ${CMAKE_CURRENT_LIST_DIR}/euler_encoding.cpp
  ${CMAKE_CURRENT_LIST_DIR}/rotation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scaler.cpp
  ${CMAKE_CURRENT_LIST_DIR}/filter.cpp
  ${CMAKE_CURRENT_LIST_DIR}/dataset.cpp
  ${CMAKE_CURRENT_LIST_DIR}/split.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pipeline.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synthetic.cpp
  ${CMAKE_CURRENT_LIST_DIR}/skeleton.cpp
  ${CMAKE_CURRENT_LIST_DIR}/plan_steps.cpp
)
target_sources(handretarget PRIVATE ${CMAKE_CURRENT_LIST_DIR}/rotation_encoding.cpp)
