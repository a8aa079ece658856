# libFuzzer targets (-DHANDRETARGET_FUZZ=ON, clang): the CSV loader, the model-file loader and the
# protocol v2 hello parser.
# The top-level CMakeLists.txt instruments everything with -fsanitize=fuzzer-no-link,address,
# undefined; these link libFuzzer's driver, the test programs link without it, so one build
# (CI's sanitize stage adds -DHANDRETARGET_SANITIZE=ON) runs the suite under ASan + UBSan and
# fuzzes. Run each target for 60 s from tests/fuzz/corpus/, as .ci/run does:
#   scripts/fuzz.sh BUILD_DIR 60
# Inputs that ever crashed go to tests/fuzz/regressions/<target>/ and are replayed by the normal
# test suite (tests/fuzz/regression_test.cpp) in every build.
foreach(target csv model_file hello)
  add_executable(handretarget_fuzz_${target} ${target}_fuzzer.cpp)
  target_link_libraries(handretarget_fuzz_${target} PRIVATE handretarget::handretarget handretarget_warnings)
  target_link_options(handretarget_fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
