# Replays the fuzz targets' past findings and seed corpus in the normal suite (the targets
# themselves are built by -DHANDRETARGET_FUZZ=ON, tests/fuzz/CMakeLists.txt).
target_sources(handretarget_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/regression_test.cpp)
