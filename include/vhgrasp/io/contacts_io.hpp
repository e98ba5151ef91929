#pragma once
/// \file
/// Tactile contacts as CSV: a header "x,y,z" or "x,y,z,nx,ny,nz", then one contact per line (design §6).

#include <filesystem>
#include <vector>

#include "vhgrasp/core/contact.hpp"

namespace vhgrasp::io {

/// The largest |coordinate| of a touch ReadContacts accepts [m].
inline constexpr double kMaxCoordinateM = 100.0;

/// Reads contacts. Empty lines and lines starting with '#' are skipped, and a UTF-8 byte-order mark before
/// the header. Normals, when given, must be unit length within 1 % (they are renormalized). Throws IoError
/// for a missing file and FormatError naming the line and column for a bad header, a wrong cell count, a
/// non-numeric or non-finite cell, a touch beyond kMaxCoordinateM, or a bad normal.
std::vector<Contact> ReadContacts(const std::filesystem::path& path);

/// Writes contacts; with normals only when every contact has one. Atomic.
void WriteContacts(const std::filesystem::path& path, const std::vector<Contact>& contacts);

}  // namespace vhgrasp::io
