#pragma once
/// \file
/// SHA-256 of bytes and files (OpenSSL), lower-case hex: how data sets, runs and models name the exact
/// files they were made from.

#include <filesystem>
#include <string>
#include <string_view>

namespace vhgrasp::io {

std::string Sha256Of(std::string_view bytes);
/// Throws IoError naming the file when it cannot be read.
std::string Sha256OfFile(const std::filesystem::path& path);

}  // namespace vhgrasp::io
