# One bench executable; each layer appends its bench_*.cpp to this list.
add_executable(handretarget_bench
  bench_memory.cpp
  bench_predict.cpp
  bench_rig.cpp
  bench_train.cpp
)
target_link_libraries(handretarget_bench PRIVATE handretarget::handretarget benchmark::benchmark
                      handretarget_warnings handretarget_tuning)
# BM_RecordRow times serve --record's row writer, which lives with the server in apps/predict.
target_sources(handretarget_bench PRIVATE ${PROJECT_SOURCE_DIR}/apps/predict/recorder.cpp)
target_include_directories(handretarget_bench PRIVATE ${PROJECT_SOURCE_DIR}/apps)
