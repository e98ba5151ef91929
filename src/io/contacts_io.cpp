#include "vhgrasp/io/contacts_io.hpp"
#include "io/json_read.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include "io/json_read.hpp"
#include "text_parse.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/atomic_write.hpp"

namespace vhgrasp::io {
namespace fs = std::filesystem;
using detail::LineWhere;
using detail::ParseDouble;
using detail::Quoted;

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(
        Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

std::vector<Contact> ReadContacts(const fs::path& path) {
  std::istringstream in(detail::ReadInputFile(path, 64u << 20, "contacts CSV"));
  static const std::vector<std::string_view> kColumns = {"x", "y", "z", "nx", "ny", "nz"};
  std::string line;
  std::size_t line_number = 0;
  std::size_t columns = 0;
  std::vector<Contact> contacts;
  while (std::getline(in, line)) {
    ++line_number;
    // A UTF-8 byte-order mark (spreadsheet exports write one) is not part of the header.
    if (line_number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const std::string_view text = Trim(line);
    if (text.empty() || text.front() == '#') continue;
    const auto cells = SplitCommas(text);
    if (columns == 0) {  // the header
      const bool xyz = cells.size() == 3 || cells.size() == 6;
      bool names_ok = xyz;
      for (std::size_t k = 0; names_ok && k < cells.size(); ++k) names_ok = cells[k] == kColumns[k];
      if (!names_ok) {
        throw FormatError(path, LineWhere(line_number),
                          "expected the header 'x,y,z' or 'x,y,z,nx,ny,nz', found " + Quoted(text, 60));
      }
      columns = cells.size();
      continue;
    }
    if (cells.size() != columns) {
      throw FormatError(path, LineWhere(line_number),
                        "expected " + std::to_string(columns) + " cells as in the header, found " +
                            std::to_string(cells.size()));
    }
    double values[6];
    for (std::size_t k = 0; k < columns; ++k) {
      const auto value = ParseDouble(cells[k]);
      if (!value || !std::isfinite(*value)) {
        throw FormatError(path,
                          LineWhere(line_number) + ", column " + std::to_string(k + 1) + " (" +
                              std::string(kColumns[k]) + ")",
                          "expected a finite number, found " + Quoted(cells[k]));
      }
      values[k] = *value;
    }
    Contact contact;
    contact.point = Eigen::Vector3d(values[0], values[1], values[2]);
    // Touches are where a hand reached, metres from the sensor: a coordinate beyond this is a unit or
    // export error, and would otherwise surface as a GPIS error about the cloud.
    if (!(contact.point.cwiseAbs().maxCoeff() <= kMaxCoordinateM)) {
      throw FormatError(path, LineWhere(line_number),
                        "expected a touch within " + FormatValue(kMaxCoordinateM) +
                            " m of the origin, found (" + FormatValue(values[0]) + ", " +
                            FormatValue(values[1]) + ", " + FormatValue(values[2]) + ")");
    }
    if (columns == 6) {
      const Eigen::Vector3d n(values[3], values[4], values[5]);
      if (std::abs(n.norm() - 1.0) > 0.01) {
        throw FormatError(path, LineWhere(line_number) + ", columns 4-6 (nx,ny,nz)",
                          "expected a unit normal (length 1 ± 0.01), found length " + FormatValue(n.norm()));
      }
      contact.normal = n.normalized();
    }
    contacts.push_back(std::move(contact));
  }
  if (columns == 0)
    throw FormatError(path, "", "file is empty: expected the header 'x,y,z' or 'x,y,z,nx,ny,nz'");
  return contacts;
}

void WriteContacts(const fs::path& path, const std::vector<Contact>& contacts) {
  const bool normals = !contacts.empty() && std::all_of(contacts.begin(), contacts.end(),
                                                        [](const Contact& c) { return c.normal; });
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary);
    if (!out) throw IoError(temporary, "cannot open for writing");
    out << (normals ? "x,y,z,nx,ny,nz\n" : "x,y,z\n") << std::setprecision(9);
    for (const Contact& c : contacts) {
      out << c.point.x() << ',' << c.point.y() << ',' << c.point.z();
      if (normals) out << ',' << c.normal->x() << ',' << c.normal->y() << ',' << c.normal->z();
      out << '\n';
    }
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  });
}

}  // namespace vhgrasp::io
