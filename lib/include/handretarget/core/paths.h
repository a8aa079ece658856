// File names are UTF-8 std::strings everywhere in the library and the apps; these hand one to the
// OS. On POSIX that is the bytes as they are. On Windows it is UTF-16 for the wide-character
// APIs: the narrow ones, and std::filesystem::path's std::string constructor, read the ANSI code
// page instead (under code page 1252 "déjà" becomes the file "dÃ©jÃ ").
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

namespace handretarget {

std::filesystem::path utf8_path(const std::string& name);
// The reverse, for names read from the file system (a directory listing) and for messages.
std::string utf8_name(const std::filesystem::path& path);
// std::fopen of a UTF-8 name (_wfopen on Windows); nullptr with errno set when it fails.
std::FILE* open_file(const std::string& name, const char* mode);

}  // namespace handretarget
