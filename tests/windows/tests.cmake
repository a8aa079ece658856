# Cross builds for Windows only: the Linux and Windows builds agree on models, predictions and
# messages (cross_platform.sh). HANDRETARGET_LINUX_BUILD_DIR holds the Linux apps.
if(NOT (WIN32 AND CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR) OR NOT TARGET handretarget-predict)
  return()
endif()
set(HANDRETARGET_LINUX_BUILD_DIR ${PROJECT_SOURCE_DIR}/build CACHE PATH "A Linux build of the apps, for the cross-platform test")
add_test(NAME windows.cross_platform_models_and_messages
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/cross_platform.sh ${CMAKE_CROSSCOMPILING_EMULATOR}
          $<TARGET_FILE:handretarget-train> $<TARGET_FILE:handretarget-predict>
          ${HANDRETARGET_LINUX_BUILD_DIR}/apps/train/handretarget-train
          ${HANDRETARGET_LINUX_BUILD_DIR}/apps/predict/handretarget-predict
          ${PROJECT_SOURCE_DIR}/configs/fcnn.json ${CMAKE_BINARY_DIR}/cross-platform-test)
set_tests_properties(windows.cross_platform_models_and_messages PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
