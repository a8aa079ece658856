# The Unity package (apps/unity) checked without Unity (tests/unity-package/check_package.mjs;
# apps/unity/README.md, "Tests"): .meta files, package.json and .asmdef schemas, layout and
# version, each assembly compiled alone against the stand-ins here, the NUnit tests under Mono,
# the tarball. Each skips (exit 77) without its tool (node, mcs/mono, nunit-console, ajv). No C++
# is involved, so sanitizer builds (CI's second stage) leave them out.
if(UNIX AND NOT HANDRETARGET_SANITIZE)
  foreach(check metas schemas layout assemblies nunit tarball)
    add_test(NAME unity.package.${check}
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/unity-package/run_check.sh ${check} ${PROJECT_SOURCE_DIR}
              ${CMAKE_BINARY_DIR}/unity-package/${check})
    set_tests_properties(unity.package.${check} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
endif()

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

# The in-process C# runtime (HandRetargetModel): one fixture trains a small model of every kind
# and runs handretarget-predict csv; the tests compare the C# predictions with it, check bad
# files, allocation and the JSON reader (runtime_test.sh; skipped, exit 77, without Mono).
set(unity_runtime_args $<TARGET_FILE:handretarget-predict> $<TARGET_FILE:handretarget-train>
    ${CMAKE_BINARY_DIR}/unity-runtime ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/../shared/data/glove)
add_test(NAME unity.runtime_models COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/runtime_test.sh models ${unity_runtime_args})
set_tests_properties(unity.runtime_models PROPERTIES FIXTURES_SETUP unity_runtime SKIP_RETURN_CODE 77 TIMEOUT 600)
# In sanitizer builds only the steps that run the C++ programs: `models` (train, info and csv on
# every kind) and `real` (csv on the real recordings); parity, alloc, badfiles, json, filters and
# sweep run Mono alone, on the files `models` made, and would only repeat the Release build's run;
# loader's C++ side (csv judging hundreds of hostile files) is the model-file fuzz target's ground.
set(unity_runtime_modes parity real alloc badfiles json filters loader sweep)
if(HANDRETARGET_SANITIZE)
  set(unity_runtime_modes real)
endif()
foreach(mode ${unity_runtime_modes})
  add_test(NAME unity.runtime_${mode} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/runtime_test.sh ${mode} ${unity_runtime_args})
  set_tests_properties(unity.runtime_${mode} PROPERTIES FIXTURES_REQUIRED unity_runtime SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()

# HandRetargetRig (C#) against `handretarget-predict retarget`: every shipped rig, both hands and
# both forms on the sample recordings, and every real recording (rig_parity_test.sh; skipped, exit
# 77, without Mono or the recordings). Mono alone judges the C# side: not in sanitizer builds.
if(NOT HANDRETARGET_SANITIZE)
  foreach(mode samples real)
    add_test(NAME unity.rig_parity_${mode}
      COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/rig_parity_test.sh ${mode} $<TARGET_FILE:handretarget-predict>
              ${CMAKE_BINARY_DIR}/unity-rig-parity-${mode} ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/../shared/data/glove)
    set_tests_properties(unity.rig_parity_${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
endif()
