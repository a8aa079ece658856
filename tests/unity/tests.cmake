# The Unity side's plain C# classes, compiled with Mono's mcs and run against the real server
# (skipped, exit 77, without mcs/mono). Uses the model5 fixture of tests/package.
if(NOT TARGET handretarget-train OR NOT TARGET handretarget-predict OR NOT UNIX)
  return()
endif()
add_test(NAME unity.mono_client_against_server
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/mono_client_test.sh $<TARGET_FILE:handretarget-predict>
          $<TARGET_FILE:handretarget-train> ${HANDRETARGET_TEST_MODEL} ${CMAKE_BINARY_DIR}/unity-test
          ${PROJECT_SOURCE_DIR})
set_tests_properties(unity.mono_client_against_server PROPERTIES
  FIXTURES_REQUIRED model5 SKIP_RETURN_CODE 77 TIMEOUT 300)
