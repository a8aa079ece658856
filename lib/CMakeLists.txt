add_library(handretarget)
add_library(handretarget::handretarget ALIAS handretarget)

# Each layer lists its own sources in lib/src/<layer>/sources.cmake, in layer order.
foreach(layer core nn models data synergy train serve)
  include(${CMAKE_CURRENT_SOURCE_DIR}/src/${layer}/sources.cmake)
endforeach()

target_include_directories(handretarget
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    ${FCCP_INCLUDE_DIR})
target_compile_features(handretarget PUBLIC cxx_std_20)
target_link_libraries(handretarget
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE $<BUILD_INTERFACE:handretarget_warnings> $<BUILD_INTERFACE:handretarget_tuning>)
set_target_properties(handretarget PROPERTIES POSITION_INDEPENDENT_CODE ON)
