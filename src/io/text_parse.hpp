#pragma once
// Private helpers for the text readers in src/io.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vhgrasp::io::detail {

/// Parses the whole of text as a floating-point number ("nan" and "inf" included; a leading '+' allowed).
inline std::optional<double> ParseDouble(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || text.empty()) return std::nullopt;
  return value;
}

/// Parses the whole of text as a non-negative integer.
inline std::optional<long long> ParseCount(std::string_view text) {
  long long value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || text.empty() || value < 0) return std::nullopt;
  return value;
}

/// Splits on spaces, tabs and carriage returns, dropping empty tokens.
inline std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) tokens.push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens;
}

inline std::string Quoted(std::string_view text, std::size_t max_length = 40) {
  std::string s(text.substr(0, max_length));
  if (text.size() > max_length) s += "...";
  return "'" + s + "'";
}

inline std::string LineWhere(std::size_t line) { return "line " + std::to_string(line); }

/// The file's extension in lower case, with its dot (".pcd").
inline std::string LowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace vhgrasp::io::detail
