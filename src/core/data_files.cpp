#include "vhgrasp/core/data_files.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <system_error>
#include <vector>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp {
namespace fs = std::filesystem;

namespace {

/// Where shipped files may be: PREFIX/share/vhgrasp beside this library (PREFIX/lib/libvhgrasp.so), then the
/// source tree's data/ (models/ beside it).
std::vector<fs::path> DataFolders() {
  std::vector<fs::path> out;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&DataFolders), &info) != 0 && info.dli_fname != nullptr) {
    std::error_code ec;
    const fs::path lib = fs::canonical(info.dli_fname, ec);
    // PREFIX/lib/libvhgrasp.so or PREFIX/lib/<multiarch>/libvhgrasp.so.
    fs::path up = ec ? fs::path() : lib.parent_path();
    for (int level = 0; level < 3 && !up.empty(); ++level, up = up.parent_path()) {
      if (fs::is_directory(up / "share" / "vhgrasp", ec)) {
        out.push_back(up / "share" / "vhgrasp");
        break;
      }
    }
  }
  out.push_back(VHGRASP_SOURCE_DATA_DIR);
  return out;
}

}  // namespace

std::optional<fs::path> FindShippedFile(const fs::path& relative) {
  std::error_code ec;
  for (const fs::path& d : DataFolders()) {
    // The source tree keeps models/ beside data/; an install puts both under share/vhgrasp.
    for (const fs::path& c : {d / relative, d.parent_path() / relative}) {
      if (fs::is_regular_file(c, ec)) return c;
    }
  }
  return std::nullopt;
}

fs::path HandFile(const std::string& name_or_path) {
  std::error_code ec;
  if (fs::exists(name_or_path, ec)) return name_or_path;
  if (const auto f = FindShippedFile(fs::path("hands") / (name_or_path + ".json"))) return *f;
  std::string known;
  for (const std::string& n : ShippedHandNames()) known += (known.empty() ? "" : ", ") + n;
  throw IoError(name_or_path, "no such hand file, and no shipped hand of that name (shipped: " +
                                  (known.empty() ? std::string("none found") : known) + ")");
}

std::optional<fs::path> ShippedModelFile(const std::string& hand) {
  return FindShippedFile(fs::path("models") / (hand + ".vgnn"));
}

std::vector<std::string> ShippedHandNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const fs::path& d : DataFolders()) {
    for (const auto& e : fs::directory_iterator(d / "hands", ec)) {
      if (e.path().extension() == ".json" &&
          std::find(names.begin(), names.end(), e.path().stem().string()) == names.end())
        names.push_back(e.path().stem().string());
    }
    if (!names.empty()) break;
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace vhgrasp
