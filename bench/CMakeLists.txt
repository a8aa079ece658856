# One bench executable; each layer appends its bench_*.cpp to this list.
add_executable(handretarget_bench
  bench_memory.cpp
  bench_predict.cpp
  bench_rig.cpp
  bench_train.cpp
)
target_link_libraries(handretarget_bench PRIVATE handretarget::handretarget benchmark::benchmark
                      handretarget_warnings handretarget_tuning)
