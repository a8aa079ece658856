# Cross-compiling for 64-bit Windows with Debian's MinGW-w64 (g++-mingw-w64-x86-64-posix: the
# posix thread model, so std::thread and std::mutex work). Used by scripts/test-windows.sh:
#   cmake -S . -B build-windows -DCMAKE_TOOLCHAIN_FILE=cmake/mingw-w64-x86_64.cmake
# The header-only dependencies (Eigen, nlohmann-json, fast-cpp-csv-parser, Catch2, Asio) are
# the build machine's Debian packages: they are plain headers, so they are found on the host
# (CMAKE_FIND_ROOT_PATH_MODE_INCLUDE/PACKAGE BOTH) while libraries come only from the MinGW
# sysroot. Tests run under Wine (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_NAME Windows)
set(CMAKE_SYSTEM_PROCESSOR x86_64)
set(CMAKE_C_COMPILER x86_64-w64-mingw32-gcc-posix)
set(CMAKE_CXX_COMPILER x86_64-w64-mingw32-g++-posix)
set(CMAKE_RC_COMPILER x86_64-w64-mingw32-windres)
# The runtime (libstdc++, libgcc, winpthread) linked in: the .exe files run without any DLL
# beside them (only Windows' own: kernel32, msvcrt, ws2_32, ...).
set(CMAKE_EXE_LINKER_FLAGS_INIT "-static")
# GCC 12's -Wrestrict false positive inside libstdc++'s std::string operator+ (GCC bug 105329,
# fixed in GCC 13): the Linux build shows it in train/suite.cpp, MinGW's in more files.
set(CMAKE_CXX_FLAGS_INIT "-Wno-restrict")
set(CMAKE_FIND_ROOT_PATH /usr/x86_64-w64-mingw32)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
find_program(HANDRETARGET_WINE NAMES wine wine64)
if(HANDRETARGET_WINE)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${HANDRETARGET_WINE})
endif()
