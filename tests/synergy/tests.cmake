target_sources(handretarget_tests PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/pca_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synergy_losses_test.cpp
)
