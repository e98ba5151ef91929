#include "vhgrasp/core/error.hpp"

#include <charconv>
#include <utility>

namespace vhgrasp {

IoError::IoError(std::filesystem::path path, const std::string& message)
    : Error(path.string() + ": " + message), path_(std::move(path)) {}

FormatError::FormatError(std::filesystem::path path, std::string where, const std::string& message)
    : Error(path.string() + (where.empty() ? "" : ": " + where) + ": " + message),
      path_(std::move(path)),
      where_(std::move(where)) {}

ModelError::ModelError(std::string layer, const std::string& expected, const std::string& found)
    : Error("layer '" + layer + "': expected " + expected + ", found " + found), layer_(std::move(layer)) {}

ModelError::ModelError(const std::string& source, std::string layer, const std::string& expected,
                       const std::string& found)
    : Error(source + ": layer '" + layer + "': expected " + expected + ", found " + found),
      layer_(std::move(layer)) {}

std::string FormatValue(double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc() ? std::string(buffer, end) : std::to_string(value);
}

std::string FormatFixed(double value, int digits) {
  char buffer[64];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, digits);
  return ec == std::errc() ? std::string(buffer, end) : std::to_string(value);
}

NotFoundError::NotFoundError(std::string stage, const std::string& message)
    : Error(stage + ": " + message), stage_(std::move(stage)) {}

}  // namespace vhgrasp
