# sources of the synergy layer
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/pca.cpp
  ${CMAKE_CURRENT_LIST_DIR}/autoencoder.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synergy_losses.cpp
)
