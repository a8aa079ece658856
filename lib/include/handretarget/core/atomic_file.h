// Writing files so that a crash or interruption never leaves a half-written result:
// write "<path>.tmp" in the same directory, flush to disk, then rename over <path> (POSIX
// fsync + rename; Windows FlushFileBuffers + MoveFileExW(REPLACE_EXISTING | WRITE_THROUGH)).
// Paths are UTF-8 (core/paths.h).
#pragma once

#include <string>
#include <string_view>

namespace handretarget {

// Throws IoError naming the path (and the OS error) if any step fails; the old file survives.
void write_file_atomically(const std::string& path, std::string_view bytes);
// The whole file; IoError naming the path if it cannot be read.
std::string read_file(const std::string& path);

}  // namespace handretarget
