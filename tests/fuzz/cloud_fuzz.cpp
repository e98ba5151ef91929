// libFuzzer target for the cloud readers (PCD and PLY, validated before PCL reads them): the first byte picks
// the extension, the rest is the file. Any bytes must give a cloud or a vhgrasp::Error, never a crash, a
// hang, runaway memory or undefined behaviour in our code. Built and run by tools/fuzz.sh.
#include <cstddef>
#include <cstdint>

#include "fuzz_file.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool ply = data[0] % 2 == 1;
  try {
    const auto r =
        vhgrasp::io::ReadCloud(vhgrasp::fuzz::InputFile(data + 1, size - 1, ply ? ".ply" : ".pcd"));
    // What is read is finite and consistent.
    if (r.cloud.empty() || !r.cloud.points.allFinite()) __builtin_trap();
    if (r.cloud.has_normals() && r.cloud.normals.cols() != r.cloud.points.cols()) __builtin_trap();
    if (!r.labels.empty() && static_cast<Eigen::Index>(r.labels.size()) != r.cloud.size()) __builtin_trap();
  } catch (const vhgrasp::Error&) {
    // Expected for bad input.
  }
  return 0;
}
