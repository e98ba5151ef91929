// libFuzzer target for the text formats: a contacts CSV, a hand file, a grasps file and a truth file. The
// first byte picks the reader; the rest is the file. Any bytes must give a result or a vhgrasp::Error, never
// a crash, a hang or undefined behaviour. Built and run by tools/fuzz.sh.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_file.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/contacts_io.hpp"
#include "vhgrasp/io/grasps_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t which = data[0] % 4;
  ++data;
  --size;
  try {
    switch (which) {
      case 0: {
        const auto contacts = vhgrasp::io::ReadContacts(vhgrasp::fuzz::InputFile(data, size, ".csv"));
        for (const auto& c : contacts) {
          if (!c.point.allFinite()) __builtin_trap();
        }
        break;
      }
      case 1: {
        const auto hand = vhgrasp::hand::HandModel::Parse(
            std::string(reinterpret_cast<const char*>(data), size), "fuzz_hand.json");
        // A hand that loads can be posed open and meshed.
        const auto poses = hand.LinkPoses(hand.JointValues(hand.preshapes().at("open")));
        if (poses.size() != hand.links().size()) __builtin_trap();
        break;
      }
      case 2:
        vhgrasp::io::ReadGrasps(vhgrasp::fuzz::InputFile(data, size, ".json"));
        break;
      default:
        vhgrasp::io::ReadTruth(vhgrasp::fuzz::InputFile(data, size, ".json"));
        break;
    }
  } catch (const vhgrasp::Error&) {
    // Expected for bad input.
  }
  return 0;
}
