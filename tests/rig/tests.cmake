target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/rig_test.cpp
)
