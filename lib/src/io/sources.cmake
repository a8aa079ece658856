# sources of the model-io layer: the model file, the trained-model bundle it holds, checkpoints,
# output-path checks; used by both train/ and serve/ (atomic writes: core/file_io, SHA-256: core/sha256)
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/output_paths.cpp
  ${CMAKE_CURRENT_LIST_DIR}/model_checkpoint.cpp
  ${CMAKE_CURRENT_LIST_DIR}/model_file.cpp
  ${CMAKE_CURRENT_LIST_DIR}/trained_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/model_plan.cpp
)
