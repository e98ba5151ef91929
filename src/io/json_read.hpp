#pragma once
// Private: JSON as every reader of the library parses it — nesting bounded, so that a hostile file (200 KB of
// '[') is an error and not a stack overflow, and values in messages cut short.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace vhgrasp::io::detail {

/// Deeper than any file the project reads (a hand file is 6 levels, a .vgnn header 5).
constexpr int kMaxJsonDepth = 64;

/// Thrown by ParseBounded for nesting deeper than kMaxJsonDepth (the caller reports it its own way).
struct JsonTooDeep : std::runtime_error {
  JsonTooDeep() : std::runtime_error("JSON nested deeper than 64 levels") {}
};

/// text as JSON (nlohmann's exceptions for invalid JSON); JsonTooDeep for nesting deeper than kMaxJsonDepth.
nlohmann::json ParseBounded(std::string_view text);

/// text as JSON. Throws FormatError naming path and the byte for invalid JSON, and for nesting deeper than
/// kMaxJsonDepth.
nlohmann::json ParseJson(std::string_view text, const std::filesystem::path& path);

/// A whole input file, for the readers of small formats (hand, grasps, truth, contacts, manifests, models):
/// refuses a missing file, a folder and a device (a character or block special file: /dev/zero would be read
/// until memory runs out) with IoError naming it; reads a regular file or a pipe (`--contacts <(...)`), cut
/// at max_bytes with an IoError saying so.
std::string ReadInputFile(const std::filesystem::path& path, std::size_t max_bytes, const char* what);

/// A value for an error message: its JSON text, cut to about 60 characters.
std::string Brief(const nlohmann::json& value);

}  // namespace vhgrasp::io::detail
