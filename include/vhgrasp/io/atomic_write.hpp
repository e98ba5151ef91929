#pragma once
/// \file
/// Writing files so that a failed write never leaves a half-written file at the target path.

#include <filesystem>
#include <functional>
#include <string>

namespace vhgrasp::io {

/// Calls write(temporary) with a fresh temporary path in the target's folder, then renames the temporary onto
/// target. If write throws, or leaves no file, the temporary is removed and the target is untouched.
/// Throws IoError (naming target) when the folder does not exist, the rename fails, or target exists and is
/// not a regular file (a device, FIFO, folder, or a link to one); a link to a regular file is followed.
void WriteFileAtomically(const std::filesystem::path& target,
                         const std::function<void(const std::filesystem::path& temporary)>& write);

/// Writes bytes to target atomically (WriteFileAtomically). Throws IoError naming target when it cannot be
/// opened or written.
void WriteBytesAtomically(const std::filesystem::path& target, const std::string& bytes);

}  // namespace vhgrasp::io
