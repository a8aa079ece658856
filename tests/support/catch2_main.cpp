// Catch2's main() for cross builds: Debian's Catch2 package ships it prebuilt for Linux only
// (libCatch2WithMain.a), so the Windows test executable compiles the header's own.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
