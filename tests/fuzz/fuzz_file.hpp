#pragma once
// For the libFuzzer targets of the file readers: the input written to a file of the given extension (the
// readers take paths), in TMPDIR, one per process.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

namespace vhgrasp::fuzz {

inline std::string InputFile(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string path =
      std::string(tmp && *tmp ? tmp : "/tmp") + "/vhgrasp_fuzz_" + std::to_string(getpid()) + extension;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace vhgrasp::fuzz
