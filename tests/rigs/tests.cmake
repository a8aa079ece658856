# The shipped rig files against their JSON schema (Ajv, pinned in tests/rigs/package-lock.json).
# node only, no C++: sanitizer builds leave it out. The same folder's npm install brings the
# WebXR generic hand's GLBs that tests/rig/rig_test.cpp reads webxr-generic-hand from.
if(UNIX AND NOT HANDRETARGET_SANITIZE)
  add_test(NAME rigs.schema COMMAND bash ${PROJECT_SOURCE_DIR}/tests/rigs/run_check.sh ${PROJECT_SOURCE_DIR})
  set_tests_properties(rigs.schema PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
endif()
