# Sourced by the build scripts (build.sh, test-windows.sh, package-windows.sh): when ccache is
# installed, ccache_flags holds the CMake option that puts it in front of the compiler, and paths
# are hashed relative to the checkout, so clones and worktrees in other folders share objects.
# Run from the checkout's top directory.
ccache_flags=()
if command -v ccache >/dev/null; then
  ccache_flags=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
  # What ccache needs to cache compiles that use a precompiled header (-DHANDRETARGET_PCH=ON);
  # nothing here uses __DATE__ or __TIME__.
  export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}"
fi
