#include "vhgrasp/io/atomic_write.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <string>
#include <system_error>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::io {

void WriteFileAtomically(const std::filesystem::path& given,
                         const std::function<void(const std::filesystem::path& temporary)>& write) {
  namespace fs = std::filesystem;
  if (given.filename().empty()) throw IoError(given, "not a file name");
  std::error_code ec;
  // Never rename a file over something that is not one (a device, a FIFO, a folder): /dev/null stays a
  // device. A link to a regular file is followed, so the link stays and its file is replaced.
  fs::path target = given;
  const fs::file_status link = fs::symlink_status(given, ec);
  if (!ec && fs::exists(link)) {
    if (fs::is_symlink(link)) {
      const fs::path resolved = fs::canonical(given, ec);
      if (ec || !fs::is_regular_file(resolved, ec))
        throw IoError(given,
                      "is a link to something that is not a regular file (a device, FIFO or folder); "
                      "give a file name");
      target = resolved;
    } else if (!fs::is_regular_file(link)) {
      throw IoError(given, fs::is_directory(link)
                               ? "is a folder; give a file name"
                               : "is not a regular file (a device or FIFO); give a file name");
    }
  }
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec))
    throw IoError(target, "cannot write: folder '" + folder.string() + "' does not exist");

  // Same folder as the target, so the final rename stays on one file system and is atomic.
  static std::atomic<unsigned> counter{0};
  const fs::path temporary =
      folder / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                std::to_string(counter.fetch_add(1)));
  try {
    write(temporary);
    if (!fs::is_regular_file(temporary, ec)) throw IoError(target, "writing produced no file");
    fs::rename(temporary, target, ec);
    if (ec) throw IoError(target, "cannot rename the written file into place: " + ec.message());
  } catch (...) {
    fs::remove(temporary, ec);
    throw;
  }
}

void WriteBytesAtomically(const std::filesystem::path& target, const std::string& bytes) {
  WriteFileAtomically(target, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    if (!out) throw IoError(target, "cannot open for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError(target, "write failed");
  });
}

}  // namespace vhgrasp::io
