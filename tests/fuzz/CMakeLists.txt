# libFuzzer targets (-DHANDRETARGET_FUZZ=ON, clang): the CSV loader and the model-file loader.
# The top-level CMakeLists.txt instruments everything with -fsanitize=fuzzer-no-link,address,
# undefined; these link libFuzzer's driver. Run (as .ci/run does):
#   build-fuzz/tests/fuzz/handretarget_fuzz_csv -max_total_time=60 CORPUS_DIR tests/fuzz/corpus/csv
# Inputs that ever crashed go to tests/fuzz/regressions/<target>/ and are replayed by the normal
# test suite (tests/data/fuzz_regression_test.cpp) in every build.
foreach(target csv model_file)
  add_executable(handretarget_fuzz_${target} ${target}_fuzzer.cpp)
  target_link_libraries(handretarget_fuzz_${target} PRIVATE handretarget::handretarget handretarget_warnings)
  target_link_options(handretarget_fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
