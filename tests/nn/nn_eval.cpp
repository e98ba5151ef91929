// Test helper for the PyTorch parity check: runs a .vgnn model on raw little-endian float32 inputs.
// Usage: vhgrasp_nn_eval MODEL.vgnn N OUT.f32 INPUT.f32...   (one file per model input, N samples each)
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/nn/network.hpp"

int main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: vhgrasp_nn_eval MODEL.vgnn N OUT.f32 INPUT.f32...\n";
    return 1;
  }
  try {
    const auto net = vhgrasp::nn::Network::Load(argv[1]);
    const int n = std::stoi(argv[2]);
    std::vector<vhgrasp::nn::Tensor> inputs;
    for (std::size_t i = 0; i < net.inputs().size(); ++i) {
      std::vector<int> shape = net.inputs()[i].shape;
      shape.insert(shape.begin(), n);
      vhgrasp::nn::Tensor t(shape);
      std::ifstream in(argv[4 + i], std::ios::binary);
      in.read(reinterpret_cast<char*>(t.data()), static_cast<std::streamsize>(t.size() * sizeof(float)));
      if (!in) throw vhgrasp::IoError(argv[4 + i], "expected " + std::to_string(t.size()) + " floats");
      inputs.push_back(std::move(t));
    }
    std::vector<const vhgrasp::nn::Tensor*> args;
    for (const auto& t : inputs) args.push_back(&t);
    vhgrasp::nn::Workspace ws;
    vhgrasp::nn::Tensor out;
    net.Run(args, out, ws);
    std::ofstream o(argv[3], std::ios::binary);
    o.write(reinterpret_cast<const char*>(out.data()),
            static_cast<std::streamsize>(out.size() * sizeof(float)));
    std::cout << "engine (" << vhgrasp::nn::SimdLevel() << "): " << out.size() << " outputs\n";
    return 0;
  } catch (const vhgrasp::Error& e) {
    std::cerr << "vhgrasp_nn_eval: " << e.what() << "\n";
    return 2;
  }
}
