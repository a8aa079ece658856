# A program that uses an installed handretarget and nothing else of the source tree:
#   cmake -S docs/examples/consumer -B consumer-build -DCMAKE_PREFIX_PATH=/where/it/was/installed
#   cmake --build consumer-build && consumer-build/handretarget-consumer MODEL.hrm
cmake_minimum_required(VERSION 3.25)
project(handretarget_consumer LANGUAGES CXX)

find_package(handretarget 0.1 CONFIG REQUIRED)

add_executable(handretarget-consumer main.cpp)
target_link_libraries(handretarget-consumer PRIVATE handretarget::handretarget)
