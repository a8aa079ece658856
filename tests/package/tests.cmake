# Tests of the installed package and of the apps as programs (run by ctest, not by Catch2).
if(NOT TARGET handretarget-train OR NOT TARGET handretarget-predict)
  return()
endif()
set(HANDRETARGET_TEST_MODEL_DIR ${CMAKE_BINARY_DIR}/test-models)
set(HANDRETARGET_TEST_MODEL ${HANDRETARGET_TEST_MODEL_DIR}/fcnn5.hrm)

# Fixture shared with tests/unity: a 5-finger FCNN trained for two epochs.
add_test(NAME fixture.model5
  COMMAND ${CMAKE_COMMAND} -DTRAIN=$<TARGET_FILE:handretarget-train>
          -DCONFIG=${PROJECT_SOURCE_DIR}/configs/fcnn.json -DOUT_DIR=${HANDRETARGET_TEST_MODEL_DIR}
          "-DEMULATOR=${CMAKE_CROSSCOMPILING_EMULATOR}"
          -P ${CMAKE_CURRENT_LIST_DIR}/make_model.cmake)
set_tests_properties(fixture.model5 PROPERTIES FIXTURES_SETUP model5 TIMEOUT 300)

# handretarget-predict info on the fixture model: layout, reply size and architecture are shown.
# (The target's name, not its file: ctest then runs it through the cross build's emulator.)
add_test(NAME apps.predict_info COMMAND handretarget-predict info --model ${HANDRETARGET_TEST_MODEL})
set_tests_properties(apps.predict_info PROPERTIES FIXTURES_REQUIRED model5
  PASS_REGULAR_EXPRESSION "TIMRP: 5 fingers, 45 angles; reply 180 bytes.*architecture.*fcnn")

# The consumer build uses the build machine's compiler and CMake package search: Linux only
# (a cross build's install has no compiler to check it with here).
if(CMAKE_CROSSCOMPILING)
  return()
endif()
set(consumer_flags "")
if(HANDRETARGET_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined")  # the installed static library needs the runtime
endif()
add_test(NAME package.install_and_build_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_BINARY_DIR}/package-test -DMODEL=${HANDRETARGET_TEST_MODEL}
          -DGENERATOR=${CMAKE_GENERATOR} -DCXX=${CMAKE_CXX_COMPILER} -DCXX_FLAGS=${consumer_flags}
          -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          -P ${CMAKE_CURRENT_LIST_DIR}/consumer_test.cmake)
set_tests_properties(package.install_and_build_consumer PROPERTIES FIXTURES_REQUIRED model5 TIMEOUT 900)
