# sources of the model-io layer: the model file, the trained-model bundle it holds and SHA-256;
# used by both train/ and serve/
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/sha256.cpp
  ${CMAKE_CURRENT_LIST_DIR}/model_file.cpp
  ${CMAKE_CURRENT_LIST_DIR}/trained_model.cpp
)
