#pragma once
/// \file
/// The one error channel of vhgrasp (STYLE.md): every failure is an exception derived from vhgrasp::Error.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace vhgrasp {

/// Base of every error vhgrasp throws. what() is a complete, human-readable message.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A caller passed a value that breaks a documented rule (an Options field out of range, mismatched sizes).
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// A file could not be opened, read, written or renamed. Carries the path.
class IoError : public Error {
 public:
  IoError(std::filesystem::path path, const std::string& message);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// A file was readable but its content is not what the format requires.
/// what() reads "FILE: WHERE: MESSAGE", WHERE being e.g. "line 12, column 3 (z)" or "byte 4096".
class FormatError : public Error {
 public:
  FormatError(std::filesystem::path path, std::string where, const std::string& message);
  const std::filesystem::path& path() const { return path_; }
  /// The place in the file: a line (and column / field), a byte offset, or a header field.
  const std::string& where() const { return where_; }

 private:
  std::filesystem::path path_;
  std::string where_;
};

/// A network model file or layer graph is inconsistent: names the layer and the expected vs found shape.
class ModelError : public Error {
 public:
  ModelError(std::string layer, const std::string& expected, const std::string& found);
  /// The same, prefixed with the model file (or other source) it came from.
  ModelError(const std::string& source, std::string layer, const std::string& expected,
             const std::string& found);
  const std::string& layer() const { return layer_; }

 private:
  std::string layer_;
};

/// A stage ran correctly but found nothing to work with (no table plane, no object, no feasible grasp).
/// The message says which step found what. Tools map it to their "nothing found" exit code.
class NotFoundError : public Error {
 public:
  NotFoundError(std::string stage, const std::string& message);
  const std::string& stage() const { return stage_; }

 private:
  std::string stage_;
};

/// A number as a message shows it: the shortest text that reads back to the same double ("0.1", "-1",
/// "1e-09").
std::string FormatValue(double value);
/// A number with a fixed count of decimals, as a report shows it ("12.3" for (12.34, 1)).
std::string FormatFixed(double value, int digits);

}  // namespace vhgrasp
