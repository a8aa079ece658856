// The command line as UTF-8, which is what every file name in the library is. On POSIX argv
// already is that. On Windows argv is in the ANSI code page, where a name outside it (most
// non-Latin ones) arrives as '?', so the wide command line is converted instead, and console
// output is switched to UTF-8 while the app runs so that printed names read as typed.
#pragma once

#include <string>
#include <vector>

namespace handretarget::app {

class Utf8Args {
 public:
  // main() starts with `Utf8Args utf8(argc, argv); argv = utf8.argv();`: the strings live as long
  // as this object.
  Utf8Args(int argc, char** argv);
  Utf8Args(const Utf8Args&) = delete;
  Utf8Args& operator=(const Utf8Args&) = delete;
  ~Utf8Args();
  char** argv() { return pointers_.data(); }

 private:
  std::vector<std::string> args_;
  std::vector<char*> pointers_;
  unsigned console_cp_ = 0;  // Windows: the console's output code page before ours, restored at exit
};

}  // namespace handretarget::app
