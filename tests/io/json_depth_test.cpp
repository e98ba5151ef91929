// Every JSON reader of the library on hostile nesting (200 KB of '['): a FormatError or ModelError naming the
// file, never a stack overflow, and no giant value dumped into the message.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/eval/evaluation.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/grasps_io.hpp"
#include "vhgrasp/nn/network.hpp"

namespace vhgrasp {
namespace {

std::string Deep(std::size_t levels) { return std::string(levels, '[') + std::string(levels, ']'); }

void Write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

/// Runs fn, which must throw an Error whose message names the nesting and stays short.
template <class Fn>
void ExpectDepthError(Fn&& fn, const std::string& what) {
  try {
    fn();
    ADD_FAILURE() << what << ": no exception";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("nested deeper than 64 levels"), std::string::npos) << what << ": " << m.substr(0, 300);
    EXPECT_LT(m.size(), 600u) << what;
  }
}

TEST(JsonDepth, EveryReaderRefusesHostileNestingWithAShortMessage) {
  const testing::TempDir dir;
  const std::string deep = Deep(100000);
  Write(dir.path() / "hand.json", R"({"format": "vhgrasp.hand/1", "name": )" + deep + "}");
  ExpectDepthError([&] { hand::HandModel::Load(dir.path() / "hand.json"); }, "hand");
  Write(dir.path() / "grasps.json",
        R"({"format": "vhgrasp.grasps/1", "frame": "C", "grasps": )" + deep + "}");
  ExpectDepthError([&] { io::ReadGrasps(dir.path() / "grasps.json"); }, "grasps");
  Write(dir.path() / "truth.json", R"({"format": "vhgrasp.truth/1", "mesh": )" + deep + "}");
  ExpectDepthError([&] { io::ReadTruth(dir.path() / "truth.json"); }, "truth");
  Write(dir.path() / "manifest.json", R"({"format": "vhgrasp.objects/1", "objects": )" + deep + "}");
  ExpectDepthError([&] { eval::ListObjects(dir.path() / "manifest.json"); }, "manifest");
  Write(dir.path() / "split.json", R"({"format": "vhgrasp.splits/1", "train": )" + deep + "}");
  ExpectDepthError([&] { eval::ReadSplit(dir.path() / "split.json"); }, "split");
  // A .vgnn whose header is the deep array.
  const std::string header = deep;
  std::string vgnn("VGNN", 4);
  const std::uint32_t version = 1;
  const std::uint64_t length = header.size();
  vgnn.append(reinterpret_cast<const char*>(&version), 4);
  vgnn.append(reinterpret_cast<const char*>(&length), 8);
  vgnn += header;
  ExpectDepthError([&] { nn::Network::FromBytes(vgnn, "deep.vgnn"); }, "vgnn");
  // 64 levels are fine for the parser (the reader then says what it expected instead).
  Write(dir.path() / "ok.json",
        R"({"format": "vhgrasp.grasps/1", "frame": "C", "grasps": )" + Deep(60) + "}");
  try {
    io::ReadGrasps(dir.path() / "ok.json");
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find("nested deeper"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vhgrasp
