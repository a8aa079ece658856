add_executable(handretarget-train main.cpp ${PROJECT_SOURCE_DIR}/apps/common/utf8_args.cpp)
target_include_directories(handretarget-train PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(handretarget-train PRIVATE handretarget::handretarget handretarget_warnings
                      handretarget_tuning handretarget_cli)
install(TARGETS handretarget-train RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
