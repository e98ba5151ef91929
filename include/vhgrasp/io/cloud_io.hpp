#pragma once
/// \file
/// Point-cloud files: PCD (ascii, binary, binary_compressed) and PLY, read and written through PCL (design
/// §6).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/point_cloud.hpp"

namespace vhgrasp::io {

/// PCD data encodings.
enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };
std::string_view ToString(PcdEncoding encoding);
/// Parses "ascii", "binary" or "binary_compressed"; throws InvalidArgument otherwise.
PcdEncoding ParsePcdEncoding(std::string_view text);

/// What ReadCloud found besides the cloud.
struct CloudReadResult {
  PointCloud cloud;                    ///< finite points only; normals when the file has normal_x/y/z
  std::size_t points_in_file = 0;      ///< points stored in the file, finite or not
  std::size_t dropped_non_finite = 0;  ///< points dropped for a non-finite coordinate (or normal)
  int width = 0;                       ///< the file's WIDTH × HEIGHT (HEIGHT > 1: organized)
  int height = 0;
  /// One per point of cloud: the file's integer field "label" (e.g. the mOSD ground-truth segmentation),
  /// when it has one; else empty.
  std::vector<std::uint32_t> labels;
  /// What was read but looks wrong, each naming the file and place: data after the points a PCD header
  /// declares (not read). Tools print these to stderr.
  std::vector<std::string> warnings;
};

/// Reads a .pcd or .ply cloud (by extension, case-insensitive). Fields x y z are required; normal_x normal_y
/// normal_z, rgb / rgba and an integer label are read when present; other fields are ignored. The PCD
/// VIEWPOINT becomes the cloud's sensor pose (PLY has none: identity). Points with a non-finite coordinate or
/// normal are dropped and counted. Throws IoError (missing or unreadable file) or FormatError naming the file
/// and the place: empty file, bad or inconsistent header, truncated binary data, wrong field count or
/// non-numeric value on an ascii line, a cloud with no finite point.
CloudReadResult ReadCloud(const std::filesystem::path& path);

/// Writes a .pcd (in the given encoding) or a binary .ply cloud, with normals and colours when the cloud has
/// them and, for PCD, the sensor pose as VIEWPOINT (PLY cannot keep it). Atomic: written to a temporary name
/// and renamed.
void WriteCloud(const std::filesystem::path& path, const PointCloud& cloud,
                PcdEncoding encoding = PcdEncoding::kBinary);

}  // namespace vhgrasp::io
