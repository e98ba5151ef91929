// libFuzzer target for the .vgnn loader: any bytes must give a Network or a vhgrasp::Error, never a crash,
// a hang or undefined behaviour. Built and run by tools/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/nn/network.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto net = vhgrasp::nn::Network::FromBytes(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.vgnn");
    // A model that loads must also survive a forward pass on zeros when it is small.
    long long elements = 0;
    std::vector<vhgrasp::nn::Tensor> inputs;
    for (const auto& in : net.inputs()) {
      std::vector<int> shape = in.shape;
      long long n = 1;
      for (int d : shape) n *= d;
      elements += n;
      shape.insert(shape.begin(), 1);
      if (elements <= 4096) inputs.emplace_back(shape);
    }
    if (elements <= 4096 && net.MultiplyAdds() <= 1'000'000) {
      std::vector<const vhgrasp::nn::Tensor*> args;
      for (const auto& t : inputs) args.push_back(&t);
      vhgrasp::nn::Workspace ws;
      vhgrasp::nn::Tensor out;
      net.Run(args, out, ws);
    }
  } catch (const vhgrasp::Error&) {
  }
  return 0;
}
