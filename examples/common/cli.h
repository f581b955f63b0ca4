#pragma once
// Small helpers shared by the command-line tools: argument parsing, JSON output, a progress bar.
// Tools exit with 0 on success, 1 on a runtime failure, 2 on a usage error, 3 when a registration
// ran but did not converge.

#include "process_heap.h"

#include <pcl_dgr/version.h>

#include <Eigen/Core>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace pcl_dgr_cli {

enum ExitCode { kOk = 0, kRuntimeError = 1, kUsageError = 2, kNotConverged = 3 };

/// Thrown for bad command lines; runMain() prints it with a hint and exits with kUsageError.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// @brief Prints "TOOL VERSION" when `--version` is among the options; true if it was.
inline bool printVersionIfAsked(const char* tool, int argc, char** argv)
{
  for (int i = 1; i < argc && std::string(argv[i]) != "--"; ++i)
    if (std::string(argv[i]) == "--version") {
      std::cout << tool << " " << pcl_dgr::version() << "\n";
      return true;
    }
  return false;
}

/// @brief Runs a tool's body under the one policy of every tool: `--version` prints "TOOL VERSION"
/// and exits with kOk before anything else; a UsageError prints "TOOL: message" and a hint to
/// --help and exits with kUsageError, any other exception prints "TOOL: message" and exits with
/// kRuntimeError. `body` returns the tool's exit code. The heap is prepared for a short run first
/// (prepareHeapForShortRun()).
template <typename Body>
int runMain(const char* tool, int argc, char** argv, Body&& body)
{
  prepareHeapForShortRun();
  if (printVersionIfAsked(tool, argc, argv))
    return kOk;
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << tool << ": " << e.what() << "\nTry '" << tool << " --help'.\n";
    return kUsageError;
  } catch (const std::exception& e) {
    std::cerr << tool << ": " << e.what() << "\n";
    return kRuntimeError;
  }
}

/// GNU-style parser: `--name value`, `--name=value`, `--flag`, positionals.
class Args {
public:
  Args(int argc, char** argv, const std::vector<std::string>& flags, const std::vector<std::string>& options)
  {
    auto known = [](const std::vector<std::string>& v, const std::string& s) {
      for (const auto& x : v)
        if (x == s)
          return true;
      return false;
    };
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "--") {
        for (++i; i < argc; ++i)
          positional_.push_back(argv[i]);
        break;
      }
      if (a.rfind("--", 0) == 0) {
        std::string name = a.substr(2), value;
        const auto eq = name.find('=');
        const bool has_value = eq != std::string::npos;
        if (has_value) {
          value = name.substr(eq + 1);
          name = name.substr(0, eq);
        }
        if (known(flags, name)) {
          if (has_value)
            throw UsageError("option --" + name + " takes no value");
          values_[name] = "1";
        } else if (known(options, name)) {
          if (!has_value) {
            if (i + 1 >= argc)
              throw UsageError("option --" + name + " needs a value");
            value = argv[++i];
          }
          values_[name] = value;
        } else {
          throw UsageError("unknown option --" + name);
        }
      } else if (a == "-h") {
        values_["help"] = "1";
      } else {
        positional_.push_back(a);
      }
    }
  }

  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const
  {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }
  double getDouble(const std::string& name, double fallback) const
  {
    if (!has(name))
      return fallback;
    try {
      size_t used = 0;
      const double v = std::stod(get(name), &used);
      if (used != get(name).size() || !std::isfinite(v))
        throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw UsageError("--" + name + " expects a number, got '" + get(name) + "'");
    }
  }
  long long getInt(const std::string& name, long long fallback) const
  {
    if (!has(name))
      return fallback;
    try {
      size_t used = 0;
      const long long v = std::stoll(get(name), &used);
      if (used != get(name).size())
        throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw UsageError("--" + name + " expects an integer, got '" + get(name) + "'");
    }
  }
  const std::vector<std::string>& positional() const { return positional_; }

private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

/// Minimal JSON writer (objects, arrays, numbers, strings, booleans) with correct escaping.
class Json {
public:
  static std::string quote(const std::string& s)
  {
    std::ostringstream o;
    o << '"';
    for (unsigned char c : s) {
      switch (c) {
      case '"': o << "\\\""; break;
      case '\\': o << "\\\\"; break;
      case '\n': o << "\\n"; break;
      case '\t': o << "\\t"; break;
      case '\r': o << "\\r"; break;
      default:
        if (c < 0x20)
          o << "\\u" << std::hex << std::setw(4) << std::setfill('0') << int(c) << std::dec;
        else
          o << c;
      }
    }
    o << '"';
    return o.str();
  }
  static std::string number(double v)
  {
    if (!std::isfinite(v))
      return "null";
    std::ostringstream o;
    o << std::setprecision(10) << v;
    return o.str();
  }
  static std::string boolean(bool b) { return b ? "true" : "false"; }
  /// A row-major 4x4 matrix as 16 numbers.
  static std::string matrix(const Eigen::Matrix4d& T)
  {
    std::ostringstream o;
    o << '[';
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        o << (r || c ? ", " : "") << number(T(r, c));
    o << ']';
    return o.str();
  }
};

/// Builds one JSON object member by member, in insertion order.
class JsonObject {
public:
  JsonObject& raw(const std::string& key, const std::string& json)
  {
    members_.emplace_back(key, json);
    return *this;
  }
  JsonObject& str(const std::string& key, const std::string& v) { return raw(key, Json::quote(v)); }
  JsonObject& num(const std::string& key, double v) { return raw(key, Json::number(v)); }
  JsonObject& boolean(const std::string& key, bool v) { return raw(key, Json::boolean(v)); }
  std::string dump() const
  {
    std::ostringstream o;
    o << '{';
    for (size_t i = 0; i < members_.size(); ++i)
      o << (i ? ", " : "") << Json::quote(members_[i].first) << ": " << members_[i].second;
    o << '}';
    return o.str();
  }

private:
  std::vector<std::pair<std::string, std::string>> members_;
};

/// A progress bar on stderr, drawn only when stderr is a terminal (or when forced), so logs and
/// pipes stay clean.
class ProgressBar {
public:
  ProgressBar(std::size_t total, std::string label, bool enabled = true)
      : total_(total), label_(std::move(label)), enabled_(enabled && isatty(fileno(stderr))),
        start_(std::chrono::steady_clock::now())
  {}
  ~ProgressBar() { finish(); }
  void update(std::size_t done, const std::string& note = "")
  {
    if (!enabled_)
      return;
    const double frac = total_ ? static_cast<double>(done) / total_ : 1.0;
    const int width = 30, filled = static_cast<int>(frac * width);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = done ? elapsed * (total_ - done) / done : 0.0;
    std::fprintf(stderr, "\r%s [%s%s] %zu/%zu %3.0f%% %.0fs elapsed, ~%.0fs left %s\033[K", label_.c_str(),
                 std::string(static_cast<size_t>(filled), '#').c_str(),
                 std::string(static_cast<size_t>(width - filled), '.').c_str(), done, total_, 100 * frac, elapsed, eta,
                 note.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish()
  {
    if (enabled_ && drawn_) {
      std::fprintf(stderr, "\n");
      drawn_ = false;
    }
  }

private:
  std::size_t total_;
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
};

/// @brief The non-empty items of a separated list ("a,b,,c" -> a, b, c).
inline std::vector<std::string> splitList(const std::string& s, char separator = ',')
{
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, separator))
    if (!item.empty())
      out.push_back(item);
  return out;
}

/// @brief Every value of a repeatable option (`--name V` or `--name=V`), in command-line order;
/// Args keeps only the last occurrence.
inline std::vector<std::string> allValues(int argc, char** argv, const std::string& name)
{
  std::vector<std::string> out;
  const std::string flag = "--" + name;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == flag && i + 1 < argc)
      out.push_back(argv[++i]);
    else if (a.rfind(flag + "=", 0) == 0)
      out.push_back(a.substr(flag.size() + 1));
  }
  return out;
}

} // namespace pcl_dgr_cli
