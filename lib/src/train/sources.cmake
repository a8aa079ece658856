# sources of the training layer
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/optimizer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/finetune.cpp
  ${CMAKE_CURRENT_LIST_DIR}/finetune_safety.cpp
  ${CMAKE_CURRENT_LIST_DIR}/metrics.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pose_metrics.cpp
  ${CMAKE_CURRENT_LIST_DIR}/baseline.cpp
  ${CMAKE_CURRENT_LIST_DIR}/losses.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synergy_config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/synergy_training.cpp
  ${CMAKE_CURRENT_LIST_DIR}/epoch_loop.cpp
  ${CMAKE_CURRENT_LIST_DIR}/trainer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/svg_plot.cpp
  ${CMAKE_CURRENT_LIST_DIR}/suite.cpp
  ${CMAKE_CURRENT_LIST_DIR}/weight_average.cpp
  ${CMAKE_CURRENT_LIST_DIR}/augment.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ensemble.cpp
  ${CMAKE_CURRENT_LIST_DIR}/lr_schedule.cpp
)
