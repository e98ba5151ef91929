#include "io/json_read.hpp"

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

std::string Brief(const nlohmann::json& value) {
  if (value.is_structured() && value.size() > 8)
    return value.is_array() ? "[...] (an array)" : "{...} (an object)";
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

}  // namespace vhgrasp::io::detail
