# handretarget-predict (serve / csv / info) and handretarget-loadgen. Asio is standalone and
# header-only (Debian libasio-dev); only server.cpp, replay.cpp, page_server.cpp and loadgen.cpp include it.
if(NOT ASIO_INCLUDE_DIR)
  find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED DOC "standalone Asio (Debian libasio-dev)")
endif()

add_library(handretarget_asio INTERFACE)
target_include_directories(handretarget_asio SYSTEM INTERFACE ${ASIO_INCLUDE_DIR})
target_compile_definitions(handretarget_asio INTERFACE ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(handretarget_asio INTERFACE Threads::Threads)
if(WIN32)
  # Winsock; Windows 10 and later (asio picks its APIs by _WIN32_WINNT).
  target_compile_definitions(handretarget_asio INTERFACE _WIN32_WINNT=0x0A00 WIN32_LEAN_AND_MEAN NOMINMAX)
  target_link_libraries(handretarget_asio INTERFACE ws2_32 mswsock)
  set(HANDRETARGET_SERVER_PLATFORM platform_windows.cpp)
else()
  set(HANDRETARGET_SERVER_PLATFORM platform_posix.cpp)
endif()

add_executable(handretarget-predict main.cpp server.cpp recorder.cpp replay.cpp rig_commands.cpp view.cpp page_server.cpp ${HANDRETARGET_SERVER_PLATFORM}
               ${PROJECT_SOURCE_DIR}/apps/common/utf8_args.cpp)
target_include_directories(handretarget-predict PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(handretarget-predict PRIVATE handretarget::handretarget handretarget_warnings
                      handretarget_tuning handretarget_asio handretarget_cli)
install(TARGETS handretarget-predict RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(handretarget-loadgen loadgen.cpp)
target_include_directories(handretarget-loadgen PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(handretarget-loadgen PRIVATE handretarget::handretarget handretarget_warnings
                      handretarget_tuning handretarget_asio handretarget_cli)

# view: the page's bundle (three.js, onnxruntime-web) made at build time by esbuild from
# viewer/node_modules (npm ci in scripts/install-deps.sh); nothing is fetched when the page runs.
# --serve: page_server.cpp, on the same standalone Asio as the glove server.
include(${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.cmake)
