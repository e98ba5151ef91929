#pragma once
// Shared plumbing of the vhgrasp-* tools: exit codes (design §7), error reporting, JSON of Eigen values.

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <exception>
#include <filesystem>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/timer.hpp"

namespace vhgrasp::cli {

/// Exit codes of every tool (design §7).
enum ExitCode : int {
  kSuccess = 0,
  kUsage = 1,      ///< bad command line or option value
  kBadInput = 2,   ///< unreadable or invalid input file
  kNoObject = 3,   ///< no object found
  kNoGrasp = 4,    ///< no feasible grasp
  kInternal = 70,  ///< a bug: please report it with the command line
};

/// Parses the command line; returns an exit code when the tool should stop (help printed or a usage error).
inline std::optional<int> Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kSuccess : kUsage;
  }
}

/// Runs body, mapping vhgrasp's errors to exit codes with the message on stderr.
/// not_found_code is the code for NotFoundError (kNoObject or kNoGrasp, depending on the tool's stage).
inline int Guard(const char* tool, int not_found_code, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InvalidArgument& e) {
    std::cerr << tool << ": " << e.what() << "\n";
    return kUsage;
  } catch (const NotFoundError& e) {
    std::cerr << tool << ": " << e.what() << "\n";
    return not_found_code;
  } catch (const Error& e) {  // IoError, FormatError, ModelError
    std::cerr << tool << ": " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << tool << ": internal error: " << e.what() << "\n";
    return kInternal;
  }
}

/// A file shipped in data/ (hands, scenes): next to an installed tool (PREFIX/share/vhgrasp/...), else in the
/// source tree the tool was built from. Returns the path, or throws IoError listing where it looked.
inline std::filesystem::path FindDataFile(const std::filesystem::path& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "vhgrasp" / relative);
  candidates.push_back(fs::path(VHGRASP_SOURCE_DATA_DIR) / relative);
  std::string tried;
  for (const auto& c : candidates) {
    if (fs::exists(c, ec)) return c;
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  throw IoError(relative, "not found (looked in " + tried + ")");
}

/// A hand given as a shipped name (data/hands/NAME.json) or a path to a hand file.
inline std::filesystem::path HandFile(const std::string& name_or_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(name_or_path, ec)) return name_or_path;
  return FindDataFile(fs::path("hands") / (name_or_path + ".json"));
}

inline nlohmann::ordered_json ToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// A transform as a nested 4×4 array of rows (design §2).
inline nlohmann::ordered_json ToJson(const Eigen::Isometry3d& T) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  const Eigen::Matrix4d m = T.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

inline nlohmann::ordered_json ToJson(const Timings& timings) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const auto& [name, ms] : timings.entries()) out[name] = ms;
  return out;
}

/// Adds "--NAME x y z" filling an optional vector.
inline CLI::Option* AddVector3(CLI::App& app, const std::string& name, std::optional<Eigen::Vector3d>& target,
                               const std::string& help) {
  return app
      .add_option_function<std::vector<double>>(
          name, [&target](const std::vector<double>& v) { target = Eigen::Vector3d(v[0], v[1], v[2]); }, help)
      ->expected(3)
      ->type_name("X Y Z");
}

}  // namespace vhgrasp::cli
