#pragma once
/// \file
/// The files vhgrasp ships (hands, models): found beside the installed library (PREFIX/share/vhgrasp/...),
/// else in the source tree it was built from, so that the tools, the Python module and a user's program find
/// them the same way.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vhgrasp {

/// A shipped file by its path relative to the data folder (e.g. "hands/armar6.json"), or nothing.
std::optional<std::filesystem::path> FindShippedFile(const std::filesystem::path& relative);

/// A hand by a shipped name (armar6, parallel_jaw, parallel_jaw_wide: data/hands/NAME.json) or a path to a
/// hand file. Throws IoError naming what was looked for and where.
std::filesystem::path HandFile(const std::string& name_or_path);

/// The shipped S6 model of a hand (models/HAND.vgnn), or nothing.
std::optional<std::filesystem::path> ShippedModelFile(const std::string& hand);

/// The names of the shipped hands (data/hands/*.json), sorted; empty when none is found.
std::vector<std::string> ShippedHandNames();

}  // namespace vhgrasp
