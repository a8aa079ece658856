# The apps' command lines are CLI11 (Debian libcli11-dev, header-only): apps/common/cli.h.
if(NOT TARGET CLI11::CLI11)  # a cross build imports it from cmake/host_headers.cmake
  find_package(CLI11 2.1 REQUIRED CONFIG)
endif()
add_library(handretarget_cli INTERFACE)
target_include_directories(handretarget_cli INTERFACE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(handretarget_cli INTERFACE CLI11::CLI11)

add_subdirectory(train)
add_subdirectory(predict)
