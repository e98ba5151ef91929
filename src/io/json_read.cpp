#include "io/json_read.hpp"

#include <fstream>
#include <vector>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::io::detail {

nlohmann::json ParseBounded(std::string_view text) {
  const nlohmann::json::parser_callback_t bound = [](int depth, nlohmann::json::parse_event_t,
                                                     nlohmann::json&) {
    if (depth > kMaxJsonDepth) throw JsonTooDeep{};
    return true;
  };
  return nlohmann::json::parse(text.begin(), text.end(), bound);
}

nlohmann::json ParseJson(std::string_view text, const std::filesystem::path& path) {
  try {
    return ParseBounded(text);
  } catch (const JsonTooDeep& e) {
    throw FormatError(path, "", e.what());
  } catch (const nlohmann::json::parse_error& e) {
    throw FormatError(path, "byte " + std::to_string(e.byte), std::string("not JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {  // a number too large for a double: out_of_range
    throw FormatError(path, "", std::string("not JSON: ") + e.what());
  }
}

std::string ReadInputFile(const std::filesystem::path& path, std::size_t max_bytes, const char* what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw IoError(path, "no such file");
  if (fs::is_directory(st)) throw IoError(path, std::string("is a folder, not a ") + what);
  if (fs::is_character_file(st) || fs::is_block_file(st))
    throw IoError(path, std::string("is a device, not a ") + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open for reading");
  std::string bytes;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    bytes.append(buf.data(), static_cast<std::size_t>(in.gcount()));
    if (bytes.size() > max_bytes)
      throw IoError(path, std::string("more than ") + std::to_string(max_bytes >> 20) +
                              " MiB: too large for a " + what);
  }
  if (in.bad()) throw IoError(path, "read failed");
  return bytes;
}

std::string Brief(const nlohmann::json& value) {
  if (value.is_structured() && value.size() > 8)
    return value.is_array() ? "[...] (an array)" : "{...} (an object)";
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

}  // namespace vhgrasp::io::detail
