// Tiny command-line parsing shared by the apps: "--flag value", "--flag v1 v2 ..." lists and
// boolean switches, with errors that name the flag. Header-only; apps stay thin.
#pragma once

#include <charconv>
#include <cstdio>
#include <exception>
#include <functional>
#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace handretarget::cli {

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Args {
 public:
  // flags: names (without "--") that take values; multi: names that take one or more values;
  // switches: names that take none.
  Args(int argc, char** argv, int first, const std::set<std::string>& flags,
       const std::set<std::string>& multi, const std::set<std::string>& switches) {
    for (int i = first; i < argc; ++i) {
      std::string a = argv[i];
      if (a.rfind("--", 0) != 0) throw UsageError("unexpected argument '" + a + "'");
      std::string name = a.substr(2);
      std::string inline_value;
      bool has_inline = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_inline = true;
      }
      if (switches.count(name)) {
        if (has_inline) throw UsageError("--" + name + " takes no value");
        switches_.insert(name);
      } else if (flags.count(name)) {
        if (values_.count(name)) throw UsageError("--" + name + " given twice");
        if (has_inline) {
          values_[name] = {inline_value};
        } else {
          if (i + 1 >= argc) throw UsageError("--" + name + " needs a value");
          values_[name] = {argv[++i]};
        }
      } else if (multi.count(name)) {
        auto& v = values_[name];
        if (has_inline) v.push_back(inline_value);
        while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) v.push_back(argv[++i]);
        if (v.empty()) throw UsageError("--" + name + " needs at least one value");
      } else {
        throw UsageError("unknown option --" + name + " (see --help)");
      }
    }
  }

  bool has(const std::string& name) const { return values_.count(name) || switches_.count(name); }
  std::string get(const std::string& name, const std::string& fallback = "") const {
    auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second.front();
  }
  std::string require(const std::string& name) const {
    if (!values_.count(name)) throw UsageError("missing required option --" + name);
    return get(name);
  }
  std::vector<std::string> list(const std::string& name) const {
    auto it = values_.find(name);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
  }
  template <typename T>
  T number(const std::string& name, T fallback) const {
    if (!values_.count(name)) return fallback;
    const std::string s = get(name);
    T v{};
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size()) {
      throw UsageError("--" + name + ": '" + s + "' is not a valid number");
    }
    return v;
  }

 private:
  std::map<std::string, std::vector<std::string>> values_;
  std::set<std::string> switches_;
};

// The apps' main(): prints usage for no arguments (exit 2) or --help/-h/help (exit 0), runs
// dispatch(cmd), and reports errors on one line without a stack trace: a UsageError exits 2,
// any other exception 1.
inline int run_main(const char* app, const char* usage, int argc, char** argv,
                    const std::function<int(const std::string& cmd)>& dispatch) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "--help" || cmd == "-h" || cmd == "help" || argc == 1) {
      std::fputs(usage, stdout);
      return argc == 1 ? 2 : 0;
    }
    return dispatch(cmd);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n(run %s --help for usage)\n", app, e.what(), app);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", app, e.what());
    return 1;
  }
}

}  // namespace handretarget::cli
