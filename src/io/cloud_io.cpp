#include "vhgrasp/io/cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "text_parse.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/atomic_write.hpp"

namespace vhgrasp::io {
namespace fs = std::filesystem;
using detail::LineWhere;
using detail::LowerExtension;
using detail::ParseCount;
using detail::ParseDouble;
using detail::Quoted;
using detail::SplitWhitespace;

std::string_view ToString(PcdEncoding encoding) {
  switch (encoding) {
    case PcdEncoding::kAscii:
      return "ascii";
    case PcdEncoding::kBinary:
      return "binary";
    case PcdEncoding::kBinaryCompressed:
      return "binary_compressed";
  }
  return "unknown";
}

PcdEncoding ParsePcdEncoding(std::string_view text) {
  for (auto e : {PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    if (text == ToString(e)) return e;
  }
  throw InvalidArgument("PCD encoding '" + std::string(text) +
                        "': expected ascii, binary or binary_compressed");
}

namespace {

/// Opens path for reading or throws IoError; throws FormatError when the file is empty.
std::ifstream OpenNonEmpty(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path, "no such file");
  if (fs::is_directory(path, ec)) throw IoError(path, "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open for reading");
  if (fs::file_size(path, ec) == 0) throw FormatError(path, "", "file is empty");
  return in;
}

/// Checks that every line of an ascii data section has the expected number of numeric tokens.
/// first_line is the 1-based number of the first data line; names[k] names the k-th token.
/// Returns a warning when non-empty lines follow the declared rows (they are not read), else "".
std::string CheckAsciiRows(const fs::path& path, std::istream& in, std::size_t rows, std::size_t first_line,
                           const std::vector<std::string>& names) {
  std::string line;
  std::size_t row = 0;
  std::size_t line_number = first_line - 1;
  while (row < rows && std::getline(in, line)) {
    ++line_number;
    const auto tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    if (tokens.size() != names.size()) {
      throw FormatError(path, LineWhere(line_number),
                        "expected " + std::to_string(names.size()) + " values (one per field), found " +
                            std::to_string(tokens.size()));
    }
    for (std::size_t k = 0; k < tokens.size(); ++k) {
      if (!ParseDouble(tokens[k])) {
        throw FormatError(
            path, LineWhere(line_number) + ", column " + std::to_string(k + 1) + " (" + names[k] + ")",
            "expected a number, found " + Quoted(tokens[k]));
      }
    }
    ++row;
  }
  if (row < rows) {
    throw FormatError(
        path, LineWhere(line_number + 1),
        "truncated data: expected " + std::to_string(rows) + " points, found " + std::to_string(row));
  }
  std::size_t extra = 0;
  std::size_t first_extra = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (SplitWhitespace(line).empty()) continue;
    if (extra++ == 0) first_extra = line_number;
  }
  if (extra == 0) return "";
  return path.string() + ": " + LineWhere(first_extra) + ": " + std::to_string(extra) +
         " data line(s) after the " + std::to_string(rows) + " points the header declares were not read";
}

// --- PCD
// -------------------------------------------------------------------------------------------------------

/// PCL's header parser does not stop at DATA: it goes on reading lines as header lines (from the data's
/// first bytes) while they are empty, comments or VERSION, and applies any other keyword it meets there,
/// while the data are read from after the DATA line. A FIELDS, SIZE, COUNT or POINTS line there crashed it
/// (found by tools/fuzz.sh): refuses the lines PCL would apply.
void RefuseHeaderLinesAfterData(const fs::path& path, std::streamoff data_start, std::size_t data_line) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(data_start);
  static const std::vector<std::string_view> kApplied = {"FIELDS", "COLUMNS", "SIZE",      "TYPE",   "COUNT",
                                                         "WIDTH",  "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
  std::string line;
  std::size_t line_number = data_line;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    // PCL takes the line's keyword with operator>>, which splits at any white space.
    const auto begin =
        std::find_if_not(line.begin(), line.end(), [](unsigned char c) { return std::isspace(c); });
    const auto end = std::find_if(begin, line.end(), [](unsigned char c) { return std::isspace(c); });
    const std::string_view word(line.data() + (begin - line.begin()), static_cast<std::size_t>(end - begin));
    if (word.starts_with("#") || word.starts_with("VERSION")) continue;
    for (const std::string_view keyword : kApplied) {
      if (word.starts_with(keyword)) {
        throw FormatError(path, LineWhere(line_number),
                          "a header line (" + Quoted(word) + ") after the DATA line of line " +
                              std::to_string(data_line) + ": PCL would read it as part of the header");
      }
    }
    return;
  }
}

/// Validates a PCD header and the size of its data, so that every defect gets a message naming the place
/// before PCL (whose own diagnostics go to the console) reads the file.
/// Returns a warning for data the header does not account for (read as the header says), else "".
std::string ValidatePcd(const fs::path& path) {
  std::ifstream in = OpenNonEmpty(path);
  const auto file_size = static_cast<std::uintmax_t>(fs::file_size(path));
  std::map<std::string, std::vector<std::string>> header;
  std::map<std::string, std::size_t> header_line;
  std::string last_key;  // the keyword of the last header line
  static const std::vector<std::string> kKeys = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                                 "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto tokens = SplitWhitespace(line);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const std::string key(tokens[0]);
    if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
      throw FormatError(path, LineWhere(line_number),
                        "expected a PCD header keyword (VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, "
                        "VIEWPOINT, POINTS, DATA), found " +
                            Quoted(tokens[0]));
    }
    // The format fixes the order of the header lines, and PCL reads them in sequence (a second FIELDS after
    // SIZE resized the fields but not the sizes): each keyword at most once, in that order.
    if (header.count(key)) {
      throw FormatError(
          path, LineWhere(line_number),
          "a second " + key + " line (the first is line " + std::to_string(header_line[key]) + ")");
    }
    const auto rank = std::find(kKeys.begin(), kKeys.end(), key) - kKeys.begin();
    if (!last_key.empty() && rank < std::find(kKeys.begin(), kKeys.end(), last_key) - kKeys.begin()) {
      throw FormatError(path, LineWhere(line_number),
                        key + " after " + last_key + " (line " + std::to_string(header_line[last_key]) +
                            "): a PCD header's lines come in the order VERSION, FIELDS, SIZE, TYPE, COUNT, "
                            "WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA");
    }
    last_key = key;
    header[key] = std::vector<std::string>(tokens.begin() + 1, tokens.end());
    header_line[key] = line_number;
    if (key == "DATA") break;
  }
  for (const char* required : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS", "DATA"}) {
    if (!header.count(required)) {
      throw FormatError(path, "header", std::string("missing the ") + required + " line (not a PCD file?)");
    }
  }
  const auto where = [&](const std::string& key) { return LineWhere(header_line[key]) + " (" + key + ")"; };
  const std::vector<std::string>& fields = header["FIELDS"];
  if (fields.empty()) throw FormatError(path, where("FIELDS"), "expected at least one field name");
  if (!header.count("COUNT")) header["COUNT"] = std::vector<std::string>(fields.size(), "1");
  for (const char* key : {"SIZE", "TYPE", "COUNT"}) {
    if (header[key].size() != fields.size()) {
      throw FormatError(path, where(key),
                        "expected " + std::to_string(fields.size()) + " values (one per field), found " +
                            std::to_string(header[key].size()));
    }
  }
  std::size_t point_bytes = 0;
  std::vector<long long> counts;  // values per field
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const auto size = ParseCount(header["SIZE"][k]);
    const auto count = ParseCount(header["COUNT"][k]);
    const std::string& type = header["TYPE"][k];
    if (!size || (*size != 1 && *size != 2 && *size != 4 && *size != 8)) {
      throw FormatError(path, where("SIZE"),
                        "field " + fields[k] + ": expected 1, 2, 4 or 8, found " + Quoted(header["SIZE"][k]));
    }
    if (type != "F" && type != "I" && type != "U") {
      throw FormatError(path, where("TYPE"),
                        "field " + fields[k] + ": expected F, I or U, found " + Quoted(type));
    }
    // PCL has no 1- or 2-byte float; given one it sized a buffer from garbage (found by tools/fuzz.sh).
    if (type == "F" && *size != 4 && *size != 8) {
      throw FormatError(
          path, where("SIZE"),
          "field " + fields[k] + " of TYPE F: expected SIZE 4 or 8, found " + Quoted(header["SIZE"][k]));
    }
    if (!count || *count < 1) {
      throw FormatError(
          path, where("COUNT"),
          "field " + fields[k] + ": expected a count >= 1, found " + Quoted(header["COUNT"][k]));
    }
    // Every value takes at least one byte of the file (LZF, binary_compressed's codec, compresses by at most
    // ~100×): a larger count is refused before anything is sized by it.
    if (static_cast<std::uintmax_t>(*count) > 100 * file_size) {
      throw FormatError(path, where("COUNT"),
                        "field " + fields[k] + ": a count of " + header["COUNT"][k] +
                            " values per point, more than " + "a file of " + std::to_string(file_size) +
                            " bytes can hold");
    }
    point_bytes += static_cast<std::size_t>(*size * *count);
    counts.push_back(*count);
  }
  for (const char* axis : {"x", "y", "z"}) {
    if (std::find(fields.begin(), fields.end(), axis) == fields.end()) {
      throw FormatError(
          path, where("FIELDS"), std::string("missing the field '") + axis + "' (found fields: " + [&] {
            std::string s;
            for (const auto& f : fields) s += (s.empty() ? "" : " ") + f;
            return s;
          }() + ")");
    }
  }
  const auto single = [&](const char* key) -> long long {
    const auto& v = header[key];
    const auto n = v.size() == 1 ? ParseCount(v[0]) : std::nullopt;
    if (!n) throw FormatError(path, where(key), "expected one non-negative integer");
    return *n;
  };
  const long long width = single("WIDTH");
  const long long height = single("HEIGHT");
  long long points = 0;
  // The product overflowed for a HEIGHT of 7e18 (found by tools/fuzz.sh); no file holds that many points.
  if (__builtin_mul_overflow(width, height, &points)) {
    throw FormatError(path, where("HEIGHT"),
                      "WIDTH × HEIGHT = " + header["WIDTH"][0] + " × " + header["HEIGHT"][0] +
                          " points: more than any file holds");
  }
  if (header.count("POINTS")) {
    points = single("POINTS");
    if (points != width * height) {
      throw FormatError(path, where("POINTS"),
                        "expected WIDTH × HEIGHT = " + std::to_string(width * height) + " points, found " +
                            std::to_string(points));
    }
  }
  if (header.count("VIEWPOINT")) {
    const auto& v = header["VIEWPOINT"];
    if (v.size() != 7 ||
        std::any_of(v.begin(), v.end(), [](const std::string& t) { return !ParseDouble(t); })) {
      throw FormatError(path, where("VIEWPOINT"), "expected 7 numbers (tx ty tz qw qx qy qz)");
    }
  }
  const auto& data = header["DATA"];
  const std::string encoding = data.empty() ? "" : data[0];
  if (points == 0) throw FormatError(path, where("POINTS"), "the cloud holds no points");

  const std::streamoff data_start = in.tellg();
  RefuseHeaderLinesAfterData(path, data_start, line_number);
  const auto available = static_cast<std::uintmax_t>(data_start < 0 ? 0 : file_size - data_start);
  const auto needed = static_cast<std::uintmax_t>(points) * point_bytes;
  if (encoding == "ascii") {
    // An ascii value takes at least two bytes ("0 "): refuse a point the whole file cannot hold before naming
    // its values (short rows are CheckAsciiRows' to report).
    const auto values = static_cast<std::uintmax_t>(std::accumulate(counts.begin(), counts.end(), 0LL));
    if (values > available / 2 + 1) {
      throw FormatError(path, "byte " + std::to_string(data_start),
                        "ascii data: a point of " + std::to_string(values) + " values needs more than the " +
                            std::to_string(available) + " bytes left");
    }
    std::vector<std::string> value_names;
    for (std::size_t k = 0; k < fields.size(); ++k)
      value_names.insert(value_names.end(), counts[k], fields[k]);
    return CheckAsciiRows(path, in, static_cast<std::size_t>(points), line_number + 1, value_names);
  } else if (encoding == "binary") {
    if (available < needed) {
      throw FormatError(path, "byte " + std::to_string(data_start),
                        "truncated binary data: expected " + std::to_string(needed) + " bytes (" +
                            std::to_string(points) + " points × " + std::to_string(point_bytes) +
                            "), found " + std::to_string(available));
    }
    // No warning for bytes after the points: PCL pads binary files to whole pages.
  } else if (encoding == "binary_compressed") {
    std::uint32_t sizes[2] = {0, 0};
    if (available < sizeof(sizes) || !in.read(reinterpret_cast<char*>(sizes), sizeof(sizes))) {
      throw FormatError(path, "byte " + std::to_string(data_start),
                        "truncated binary_compressed data: the two size words are missing");
    }
    if (sizes[1] != needed) {
      throw FormatError(path, "byte " + std::to_string(data_start + 4),
                        "binary_compressed data: expected an uncompressed size of " + std::to_string(needed) +
                            " bytes (" + std::to_string(points) + " points × " + std::to_string(point_bytes) +
                            "), found " + std::to_string(sizes[1]));
    }
    if (available - sizeof(sizes) < sizes[0]) {
      throw FormatError(path, "byte " + std::to_string(data_start + 8),
                        "truncated binary_compressed data: expected " + std::to_string(sizes[0]) +
                            " compressed bytes, found " + std::to_string(available - sizeof(sizes)));
    }
  } else {
    throw FormatError(path, where("DATA"),
                      "expected ascii, binary or binary_compressed, found " + Quoted(encoding));
  }
  return "";
}

// --- PLY
// -------------------------------------------------------------------------------------------------------

std::size_t PlyTypeSize(const std::string& type) {
  static const std::map<std::string, std::size_t> kSizes = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = kSizes.find(type);
  return it == kSizes.end() ? 0 : it->second;
}

/// Validates a PLY cloud's header and its vertex data (size for binary, field count and numbers for ascii).
void ValidatePly(const fs::path& path) {
  std::ifstream in = OpenNonEmpty(path);
  const auto file_size = static_cast<std::uintmax_t>(fs::file_size(path));
  std::string line;
  std::size_t line_number = 0;
  std::string format;
  long long vertices = -1;
  bool in_vertex = false;
  bool vertex_first = true;  // the vertex element precedes every other element
  bool fixed_size = true;
  std::size_t vertex_bytes = 0;
  std::vector<std::string> names;
  bool has_end = false;
  std::string element_name;  // the element whose properties follow
  long long element_count = 0;
  std::size_t element_line = 0;
  int element_properties = 0;
  // PCL ignores a line it does not know and loops over every instance of an element, even one without a
  // property: "element x 3123709040415" hung it (found by tools/fuzz.sh's cloud_fuzz). Every line is a
  // keyword of the format, and every element has properties and no more instances than the file has bytes.
  const auto close_element = [&] {
    if (element_count > 0 && element_properties == 0) {
      throw FormatError(path, LineWhere(element_line),
                        "element '" + element_name + "' has " + std::to_string(element_count) +
                            " instances but no property");
    }
  };
  while (std::getline(in, line)) {
    ++line_number;
    const auto tokens = SplitWhitespace(line);
    if (line_number == 1) {
      if (tokens.size() != 1 || tokens[0] != "ply") {
        throw FormatError(path, LineWhere(1), "expected the PLY magic 'ply', found " + Quoted(line));
      }
      continue;
    }
    if (tokens.empty()) continue;
    // PCL's reader asserts (aborts) on an indented obj_info line (found by tools/fuzz.sh's cloud_fuzz), and
    // the format puts every keyword at the start of its line.
    if (std::isspace(static_cast<unsigned char>(line.front())) != 0) {
      throw FormatError(path, LineWhere(line_number),
                        "expected a header keyword at the start of the line, found " + Quoted(line));
    }
    if (tokens[0] == "comment" || tokens[0] == "obj_info") continue;
    if (tokens[0] == "end_header") {
      close_element();
      has_end = true;
      break;
    }
    if (tokens[0] != "format" && tokens[0] != "element" && tokens[0] != "property") {
      throw FormatError(path, LineWhere(line_number),
                        "expected a PLY header keyword (format, element, property, comment, obj_info, "
                        "end_header), found " +
                            Quoted(tokens[0]));
    }
    if (tokens[0] == "element") {
      close_element();
      const auto n = tokens.size() == 3 ? ParseCount(tokens[2]) : std::nullopt;
      if (!n) {
        throw FormatError(path, LineWhere(line_number),
                          "expected 'element NAME COUNT', found " + Quoted(line));
      }
      if (static_cast<std::uintmax_t>(*n) > file_size) {
        throw FormatError(path, LineWhere(line_number),
                          "element '" + std::string(tokens[1]) + "': " + std::string(tokens[2]) +
                              " instances, more than a file of " + std::to_string(file_size) +
                              " bytes holds");
      }
      element_name = tokens[1];
      element_count = *n;
      element_line = line_number;
      element_properties = 0;
      in_vertex = element_name == "vertex";
      if (in_vertex) {
        vertices = *n;
      } else if (vertices < 0) {
        vertex_first = false;
      }
    } else if (tokens[0] == "property") {
      if (element_line == 0) {
        throw FormatError(path, LineWhere(line_number), "a property before any element");
      }
      ++element_properties;
    }
    if (tokens[0] == "format") {
      format = tokens.size() > 1 ? std::string(tokens[1]) : "";
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
        throw FormatError(path, LineWhere(line_number),
                          "expected format ascii, binary_little_endian or binary_big_endian");
      }
    } else if (tokens[0] == "property" && in_vertex) {
      if (tokens.size() >= 2 && tokens[1] == "list") {
        fixed_size = false;
        names.emplace_back(tokens.back());
      } else if (tokens.size() == 3 && PlyTypeSize(std::string(tokens[1])) > 0) {
        vertex_bytes += PlyTypeSize(std::string(tokens[1]));
        names.emplace_back(tokens[2]);
      } else {
        throw FormatError(path, LineWhere(line_number),
                          "expected 'property TYPE NAME', found " + Quoted(line));
      }
    }
  }
  if (!has_end) throw FormatError(path, "header", "missing 'end_header'");
  if (format.empty()) throw FormatError(path, "header", "missing the 'format' line");
  if (vertices < 0) throw FormatError(path, "header", "missing 'element vertex N'");
  if (vertices == 0) throw FormatError(path, "header", "the cloud holds no points");
  for (const char* axis : {"x", "y", "z"}) {
    if (std::find(names.begin(), names.end(), axis) == names.end()) {
      throw FormatError(path, "header", std::string("missing the vertex property '") + axis + "'");
    }
  }
  if (!vertex_first || !fixed_size) return;  // sizes cannot be checked cheaply; PCL's reader decides
  if (format == "ascii") {
    // Other elements (faces) may follow the vertices: lines after them are no defect here.
    static_cast<void>(CheckAsciiRows(path, in, static_cast<std::size_t>(vertices), line_number + 1, names));
    return;
  }
  const std::streamoff data_start = in.tellg();
  const auto available = static_cast<std::uintmax_t>(data_start < 0 ? 0 : file_size - data_start);
  const auto needed = static_cast<std::uintmax_t>(vertices) * vertex_bytes;
  if (available < needed) {
    throw FormatError(path, "byte " + std::to_string(data_start),
                      "truncated binary data: expected " + std::to_string(needed) + " bytes of vertices (" +
                          std::to_string(vertices) + " × " + std::to_string(vertex_bytes) + "), found " +
                          std::to_string(available));
  }
}

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

/// Reads one value of a float32 or float64 field (other types are rejected by the caller).
float FieldValue(const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& field, std::size_t point) {
  const std::uint8_t* at = blob.data.data() + point * blob.point_step + field.offset;
  if (field.datatype == pcl::PCLPointField::FLOAT64) {
    double v = 0.0;
    std::memcpy(&v, at, sizeof v);
    return static_cast<float>(v);
  }
  float v = 0.0F;
  std::memcpy(&v, at, sizeof v);
  return v;
}

/// An integer field's value (signed or unsigned, 1 to 8 bytes), widened.
std::int64_t IntegerFieldValue(const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& field,
                               std::size_t point) {
  const std::uint8_t* at = blob.data.data() + point * blob.point_step + field.offset;
  const auto read = [at]<typename T>(T) {
    T v{};
    std::memcpy(&v, at, sizeof v);
    return static_cast<std::int64_t>(v);
  };
  switch (field.datatype) {
    case pcl::PCLPointField::INT8:
      return read(std::int8_t{});
    case pcl::PCLPointField::UINT8:
      return read(std::uint8_t{});
    case pcl::PCLPointField::INT16:
      return read(std::int16_t{});
    case pcl::PCLPointField::UINT16:
      return read(std::uint16_t{});
    case pcl::PCLPointField::INT32:
      return read(std::int32_t{});
    case pcl::PCLPointField::UINT32:
      return read(std::uint32_t{});
    case pcl::PCLPointField::INT64:
      return read(std::int64_t{});
    default:  // UINT64: values beyond int64 are not labels anyone writes
      return read(std::uint64_t{});
  }
}

CloudReadResult Convert(const fs::path& path, const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
                        const Eigen::Quaternionf& orientation) {
  const auto floating = [&](const char* name) -> const pcl::PCLPointField* {
    const pcl::PCLPointField* f = FindField(blob, name);
    if (f != nullptr && f->datatype != pcl::PCLPointField::FLOAT32 &&
        f->datatype != pcl::PCLPointField::FLOAT64) {
      throw FormatError(path, std::string("field ") + name, "expected a float32 or float64 field");
    }
    return f;
  };
  const std::array<const pcl::PCLPointField*, 3> xyz = {floating("x"), floating("y"), floating("z")};
  if (!xyz[0] || !xyz[1] || !xyz[2]) throw FormatError(path, "fields", "expected the fields x, y and z");
  const std::array<const pcl::PCLPointField*, 3> nrm = {floating("normal_x"), floating("normal_y"),
                                                        floating("normal_z")};
  const bool normals = nrm[0] && nrm[1] && nrm[2];
  const pcl::PCLPointField* rgb = FindField(blob, "rgb") ? FindField(blob, "rgb") : FindField(blob, "rgba");
  if (rgb != nullptr && pcl::getFieldSize(rgb->datatype) != 4) rgb = nullptr;  // not PCL's packed colour
  const pcl::PCLPointField* label = FindField(blob, "label");
  if (label != nullptr) {
    const auto t = label->datatype;
    if (t == pcl::PCLPointField::FLOAT32 || t == pcl::PCLPointField::FLOAT64) {
      throw FormatError(path, "field label", "expected an integer field, found a floating-point one");
    }
    if (label->count != 1) {
      throw FormatError(path, "field label",
                        "expected one value per point, found COUNT " + std::to_string(label->count));
    }
  }

  const std::size_t count = static_cast<std::size_t>(blob.width) * blob.height;
  CloudReadResult result;
  result.points_in_file = count;
  result.width = static_cast<int>(blob.width);
  result.height = static_cast<int>(blob.height);
  PointCloud& cloud = result.cloud;
  cloud.points.resize(3, static_cast<Eigen::Index>(count));
  if (normals) cloud.normals.resize(3, static_cast<Eigen::Index>(count));
  if (rgb) cloud.colors.resize(3, static_cast<Eigen::Index>(count));
  if (label) result.labels.reserve(count);
  Eigen::Index kept = 0;
  for (std::size_t i = 0; i < count; ++i) {
    Eigen::Vector3f p;
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    for (int a = 0; a < 3; ++a) {
      p[a] = FieldValue(blob, *xyz[static_cast<std::size_t>(a)], i);
      if (normals) n[a] = FieldValue(blob, *nrm[static_cast<std::size_t>(a)], i);
    }
    if (!p.allFinite() || !n.allFinite()) continue;
    cloud.points.col(kept) = p;
    if (normals) cloud.normals.col(kept) = n;
    if (rgb) {
      std::uint32_t packed = 0;
      std::memcpy(&packed, blob.data.data() + i * blob.point_step + rgb->offset, 4);
      cloud.colors.col(kept) << static_cast<std::uint8_t>(packed >> 16),
          static_cast<std::uint8_t>(packed >> 8), static_cast<std::uint8_t>(packed);
    }
    if (label) {
      const std::int64_t value = IntegerFieldValue(blob, *label, i);
      if (value < 0 || value > std::numeric_limits<std::uint32_t>::max()) {
        throw FormatError(path, "point " + std::to_string(i) + ", field label",
                          "expected a label in [0, 4294967295], found " + std::to_string(value));
      }
      result.labels.push_back(static_cast<std::uint32_t>(value));
    }
    ++kept;
  }
  result.dropped_non_finite = count - static_cast<std::size_t>(kept);
  if (kept == 0) {
    throw FormatError(path, "",
                      "no finite point: all " + std::to_string(count) +
                          " points have a NaN or infinite coordinate" + (normals ? " or normal" : ""));
  }
  cloud.points.conservativeResize(3, kept);
  if (normals) cloud.normals.conservativeResize(3, kept);
  if (rgb) cloud.colors.conservativeResize(3, kept);
  cloud.sensor_origin = origin.head<3>();
  cloud.sensor_orientation = orientation.normalized();
  return result;
}

/// Lays the cloud out as x y z [normal_x normal_y normal_z] [rgb], float32 (rgb packed as PCL does).
pcl::PCLPointCloud2 ToBlob(const PointCloud& cloud) {
  cloud.Validate();
  pcl::PCLPointCloud2 blob;
  std::vector<std::string> names = {"x", "y", "z"};
  if (cloud.has_normals()) names.insert(names.end(), {"normal_x", "normal_y", "normal_z"});
  if (cloud.has_colors()) names.emplace_back("rgb");
  for (std::size_t k = 0; k < names.size(); ++k) {
    pcl::PCLPointField field;
    field.name = names[k];
    field.offset = static_cast<std::uint32_t>(4 * k);
    field.datatype = pcl::PCLPointField::FLOAT32;
    field.count = 1;
    blob.fields.push_back(field);
  }
  blob.point_step = static_cast<std::uint32_t>(4 * names.size());
  blob.width = static_cast<std::uint32_t>(cloud.size());
  blob.height = 1;
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = true;
  blob.data.resize(static_cast<std::size_t>(blob.row_step));
  std::uint8_t* out = blob.data.data();
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    float values[7];
    int m = 0;
    for (int a = 0; a < 3; ++a) values[m++] = cloud.points(a, i);
    if (cloud.has_normals()) {
      for (int a = 0; a < 3; ++a) values[m++] = cloud.normals(a, i);
    }
    if (cloud.has_colors()) {
      const std::uint32_t packed = (std::uint32_t{cloud.colors(0, i)} << 16) |
                                   (std::uint32_t{cloud.colors(1, i)} << 8) |
                                   std::uint32_t{cloud.colors(2, i)};
      std::memcpy(&values[m++], &packed, 4);
    }
    std::memcpy(out, values, 4 * static_cast<std::size_t>(m));
    out += blob.point_step;
  }
  return blob;
}

}  // namespace

CloudReadResult ReadCloud(const fs::path& path) {
  const std::string ext = LowerExtension(path);
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int status = 0;
  std::string warning;
  // The validators let through only what PCL reads as they do; an exception from PCL all the same (a case
  // they miss) is still an error naming the file, not a terminate.
  const auto read_with_pcl = [&](auto&& reader) {
    int version = 0;
    try {
      status = reader.read(path.string(), blob, origin, orientation, version);
    } catch (const std::exception& e) {
      throw FormatError(path, "", std::string("PCL failed reading the cloud: ") + e.what());
    }
  };
  if (ext == ".pcd") {
    warning = ValidatePcd(path);
    read_with_pcl(pcl::PCDReader());
  } else if (ext == ".ply") {
    ValidatePly(path);
    read_with_pcl(pcl::PLYReader());
  } else {
    throw FormatError(path, "", "unknown cloud file extension " + Quoted(ext) + "; expected .pcd or .ply");
  }
  if (status < 0) throw FormatError(path, "", "PCL could not read the cloud (see its message above)");
  CloudReadResult result = Convert(path, blob, origin, orientation);
  if (!warning.empty()) result.warnings.push_back(std::move(warning));
  return result;
}

void WriteCloud(const fs::path& path, const PointCloud& cloud, PcdEncoding encoding) {
  const std::string ext = LowerExtension(path);
  if (ext != ".pcd" && ext != ".ply") {
    throw InvalidArgument("WriteCloud: " + path.string() + ": expected a .pcd or .ply file name");
  }
  if (cloud.empty()) throw InvalidArgument("WriteCloud: " + path.string() + ": the cloud is empty");
  const pcl::PCLPointCloud2 blob = ToBlob(cloud);
  Eigen::Vector4f origin;
  origin << cloud.sensor_origin, 0.0F;
  const Eigen::Quaternionf orientation = cloud.sensor_orientation;
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    int status = 0;
    if (ext == ".ply") {
      pcl::PLYWriter writer;
      // PLY has no VIEWPOINT; PCL's optional camera element is not read back by its own reader.
      status = writer.writeBinary(temporary.string(), blob, origin, orientation, false);
    } else {
      pcl::PCDWriter writer;
      switch (encoding) {
        case PcdEncoding::kAscii:
          status = writer.writeASCII(temporary.string(), blob, origin, orientation, 8);
          break;
        case PcdEncoding::kBinary:
          status = writer.writeBinary(temporary.string(), blob, origin, orientation);
          break;
        case PcdEncoding::kBinaryCompressed:
          status = writer.writeBinaryCompressed(temporary.string(), blob, origin, orientation);
          break;
      }
    }
    if (status < 0) throw IoError(path, "PCL could not write the cloud");
  });
}

}  // namespace vhgrasp::io
