# Cross builds (MinGW): the header-only dependencies are the build machine's Debian packages,
# which install into /usr/include beside glibc's own headers. Adding /usr/include to a Windows
# compile would pull glibc's <limits.h> into MinGW's, so each package's folder is linked into
# a private include directory and imported from there as the targets find_package would give.
set(HANDRETARGET_HOST_INCLUDE ${CMAKE_BINARY_DIR}/host-include)
file(MAKE_DIRECTORY ${HANDRETARGET_HOST_INCLUDE})
foreach(entry nlohmann eigen3/Eigen eigen3/unsupported libfccp asio asio.hpp catch2 CLI)
  get_filename_component(name ${entry} NAME)
  if(NOT EXISTS /usr/include/${entry})
    message(FATAL_ERROR "cross build: /usr/include/${entry} is missing (scripts/install-deps.sh installs it)")
  endif()
  file(CREATE_LINK /usr/include/${entry} ${HANDRETARGET_HOST_INCLUDE}/${name} SYMBOLIC)
endforeach()

add_library(Eigen3::Eigen INTERFACE IMPORTED)
target_include_directories(Eigen3::Eigen SYSTEM INTERFACE ${HANDRETARGET_HOST_INCLUDE})
add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED)
target_include_directories(nlohmann_json::nlohmann_json SYSTEM INTERFACE ${HANDRETARGET_HOST_INCLUDE})
set(FCCP_INCLUDE_DIR ${HANDRETARGET_HOST_INCLUDE})
set(ASIO_INCLUDE_DIR ${HANDRETARGET_HOST_INCLUDE})
add_library(CLI11::CLI11 INTERFACE IMPORTED)
target_include_directories(CLI11::CLI11 SYSTEM INTERFACE ${HANDRETARGET_HOST_INCLUDE})
