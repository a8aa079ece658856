# The test files that exercise platform code: files, paths and special files, child processes,
# sockets, threads, console output, allocation hooks and the CPU variants' kernels (compiled by a
# different compiler, calling convention and stack alignment on Windows), plus the apps end to end.
# -DHANDRETARGET_TEST_SET=platform builds the test program from these alone; CI's Windows stage
# uses it (scripts/test-windows.sh). The files left out test arithmetic that the Linux stages
# already run, and that reaches the Windows build through these end to end:
# windows.cross_platform_models_and_messages checks that the Windows apps train the same models,
# predict the same angles and print the same messages as the Linux ones.
# A new test of platform code goes here as well as in its layer's tests.cmake.
set(HANDRETARGET_PLATFORM_TESTS
  core/file_io_test.cpp core/paths_test.cpp core/parallel_test.cpp core/data_parallel_test.cpp
  core/cpu_dispatch_test.cpp core/cpu_norm_kernels_test.cpp
  models/inference_matvec_test.cpp
  data/csv_test.cpp data/real_data_test.cpp
  io/model_file_test.cpp io/model_format_test.cpp io/output_paths_test.cpp io/model_checkpoint_test.cpp
  train/end_to_end_test.cpp train/app_process_test.cpp train/suite_test.cpp train/config_test.cpp
  train/finetune_test.cpp train/rotation_e2e_test.cpp train/cpu_variants_test.cpp
  export/onnx_export_test.cpp
  serve/server_test.cpp serve/server_v2_test.cpp serve/server_record_test.cpp serve/view_server_test.cpp serve/predictor_test.cpp serve/alloc_test.cpp
  serve/glove_inputs_test.cpp
  apps/cli_files_test.cpp apps/cli_special_files_test.cpp apps/cli_results_test.cpp
  apps/ensemble_cli_test.cpp apps/cli_usage_test.cpp
  fuzz/regression_test.cpp
)
