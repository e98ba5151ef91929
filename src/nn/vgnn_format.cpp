// The .vgnn model file (design §6): its layer vocabulary, the reader with errors naming the layer and field,
// and the writer. The graph it describes is built and run in network.cpp.
#include <bit>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/json_read.hpp"
#include "nn/layers.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/atomic_write.hpp"
#include "vhgrasp/nn/network.hpp"

namespace vhgrasp::nn {
namespace {

using json = nlohmann::ordered_json;
static_assert(std::endian::native == std::endian::little, "the .vgnn weights are little-endian float32");

constexpr char kMagic[4] = {'V', 'G', 'N', 'N'};
constexpr std::uint32_t kVersion = 1;
constexpr const char* kFormat = "vhgrasp.vgnn/1";

struct KindName {
  LayerKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {LayerKind::kConv3d, "conv3d"},   {LayerKind::kMaxPool3d, "maxpool3d"},  {LayerKind::kDense, "dense"},
    {LayerKind::kReLU, "relu"},       {LayerKind::kLeakyReLU, "leaky_relu"}, {LayerKind::kSigmoid, "sigmoid"},
    {LayerKind::kDropout, "dropout"}, {LayerKind::kFlatten, "flatten"},      {LayerKind::kConcat, "concat"}};

std::string KindList() {
  std::string s;
  for (const auto& k : kKinds) s += (s.empty() ? "" : ", ") + std::string(k.name);
  return s;
}

}  // namespace

std::string_view ToString(LayerKind kind) {
  for (const auto& k : kKinds) {
    if (k.kind == kind) return k.name;
  }
  return "unknown";
}

LayerKind ParseLayerKind(std::string_view text) {
  for (const auto& k : kKinds) {
    if (text == k.name) return k.kind;
  }
  throw InvalidArgument("layer type '" + std::string(text) + "': expected one of " + KindList());
}

namespace {

/// Reads the header's fields with errors naming the layer and field.
struct HeaderReader {
  const std::string& source;
  [[noreturn]] void Fail(const std::string& layer, const std::string& expected,
                         const std::string& found) const {
    throw ModelError(source, layer, expected, found);
  }
  const json& Field(const json& j, const std::string& layer, const char* key) const {
    if (!j.is_object() || !j.contains(key)) Fail(layer, std::string("field '") + key + "'", "none");
    return j[key];
  }
  int Int(const json& j, const std::string& layer, const char* key) const {
    const json& v = Field(j, layer, key);
    if (!v.is_number_integer()) Fail(layer, std::string("an integer '") + key + "'", io::detail::Brief(v));
    return v.get<int>();
  }
  float Number(const json& j, const std::string& layer, const char* key) const {
    const json& v = Field(j, layer, key);
    if (!v.is_number()) Fail(layer, std::string("a number '") + key + "'", io::detail::Brief(v));
    return v.get<float>();
  }
  std::array<int, 3> Triple(const json& j, const std::string& layer, const char* key,
                            std::array<int, 3> fallback) const {
    if (!j.contains(key)) return fallback;
    const json& v = j[key];
    if (v.is_number_integer()) return {v.get<int>(), v.get<int>(), v.get<int>()};
    if (!v.is_array() || v.size() != 3 ||
        !std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number_integer(); })) {
      Fail(layer, std::string("'") + key + "' as an integer or [d, h, w]", io::detail::Brief(v));
    }
    return {v[0].get<int>(), v[1].get<int>(), v[2].get<int>()};
  }
  std::vector<int> Shape(const json& j, const std::string& layer) const {
    const json& v = Field(j, layer, "shape");
    if (!v.is_array() ||
        !std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number_integer(); })) {
      Fail(layer, "'shape' as a list of integers", io::detail::Brief(v));
    }
    return v.get<std::vector<int>>();
  }
  std::vector<float> Floats(const json& j, const std::string& layer, const char* key) const {
    if (!j.contains(key)) return {};
    const json& v = j[key];
    if (!v.is_array() || !std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number(); })) {
      Fail(layer, std::string("'") + key + "' as a list of numbers", io::detail::Brief(v));
    }
    return v.get<std::vector<float>>();
  }
};

std::uint64_t ReadU64(std::string_view b, std::size_t at) {
  std::uint64_t v = 0;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}

Network InterpretHeader(const json& h, std::string_view bytes, std::size_t weights_at, const HeaderReader& r);

}  // namespace

Network Network::FromBytes(std::string_view bytes, const std::string& source) {
  const HeaderReader r{source};
  if (bytes.size() < 16)
    r.Fail("(file)", "at least 16 bytes (magic, version, header length)",
           std::to_string(bytes.size()) + " bytes");
  if (std::memcmp(bytes.data(), kMagic, 4) != 0) {
    std::string found;
    for (int i = 0; i < 4; ++i) {
      const auto c = static_cast<unsigned char>(bytes[static_cast<std::size_t>(i)]);
      found += (c >= 32 && c < 127) ? std::string(1, static_cast<char>(c)) : "\\x" + std::to_string(c);
    }
    r.Fail("(file)", "magic \"VGNN\"", "\"" + found + "\"");
  }
  std::uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 4, 4);
  if (version != kVersion)
    r.Fail("(file)", "version " + std::to_string(kVersion), "version " + std::to_string(version));
  const std::uint64_t header_length = ReadU64(bytes, 8);
  if (header_length > bytes.size() - 16) {
    r.Fail("(header)", std::to_string(header_length) + " header bytes",
           "only " + std::to_string(bytes.size() - 16) + " (the file is truncated)");
  }
  json h;
  try {
    h = io::detail::ParseBounded(bytes.substr(16, header_length));
  } catch (const io::detail::JsonTooDeep& e) {
    r.Fail("(header)", "a JSON header", e.what());
  } catch (const json::exception& e) {  // parse errors, and numbers too large to represent
    r.Fail("(header)", "a JSON header", e.what());
  }
  try {
    return InterpretHeader(h, bytes, 16 + header_length, r);
  } catch (const json::exception& e) {  // a value of the wrong JSON type where a check did not look
    r.Fail("(header)", "values of the documented types", e.what());
  }
}

namespace {

Network InterpretHeader(const json& h, std::string_view bytes, std::size_t weights_at,
                        const HeaderReader& r) {
  const std::size_t header_length = weights_at - 16;
  const std::string& source = r.source;
  if (!h.is_object()) r.Fail("(header)", "a JSON object", h.type_name());
  if (h.contains("format") && h["format"] != kFormat)
    r.Fail("(header)", std::string("format \"") + kFormat + "\"", io::detail::Brief(h["format"]));
  std::vector<InputSpec> inputs;
  const json& ji = r.Field(h, "(header)", "inputs");
  if (!ji.is_array()) r.Fail("(header)", "'inputs' as a list", io::detail::Brief(ji));
  std::map<std::string, std::vector<int>> shapes;
  for (const json& e : ji) {
    InputSpec s;
    const json& name = r.Field(e, "(inputs)", "name");
    if (!name.is_string()) r.Fail("(inputs)", "a string 'name'", io::detail::Brief(name));
    s.name = name.get<std::string>();
    s.shape = r.Shape(e, s.name);
    s.mean = r.Floats(e, s.name, "mean");
    s.std = r.Floats(e, s.name, "std");
    shapes[s.name] = s.shape;
    inputs.push_back(std::move(s));
  }
  const json& jl = r.Field(h, "(header)", "layers");
  if (!jl.is_array()) r.Fail("(header)", "'layers' as a list", io::detail::Brief(jl));
  std::size_t at = 16 + header_length;
  std::vector<Layer> layers;
  for (std::size_t i = 0; i < jl.size(); ++i) {
    const json& e = jl[i];
    Layer l;
    const std::string where = "layers[" + std::to_string(i) + "]";
    const json& name = r.Field(e, where, "name");
    if (!name.is_string()) r.Fail(where, "a string 'name'", io::detail::Brief(name));
    l.name = name.get<std::string>();
    const json& type = r.Field(e, l.name, "type");
    if (!type.is_string()) r.Fail(l.name, "a string 'type'", io::detail::Brief(type));
    try {
      l.kind = ParseLayerKind(type.get<std::string>());
    } catch (const InvalidArgument&) {
      r.Fail(l.name, "a layer type of " + KindList(), "'" + type.get<std::string>() + "'");
    }
    const json& in = r.Field(e, l.name, "inputs");
    if (!in.is_array() || !std::all_of(in.begin(), in.end(), [](const json& v) { return v.is_string(); })) {
      r.Fail(l.name, "'inputs' as a list of names", io::detail::Brief(in));
    }
    l.inputs = in.get<std::vector<std::string>>();
    std::vector<std::vector<int>> in_shapes;
    for (const auto& n : l.inputs) {
      if (!shapes.count(n))
        r.Fail(l.name, "an input named by a graph input or an earlier layer", "'" + n + "'");
      in_shapes.push_back(shapes[n]);
    }
    if (l.kind == LayerKind::kConv3d || l.kind == LayerKind::kMaxPool3d) {
      l.kernel = r.Triple(e, l.name, "kernel", {0, 0, 0});
      if (!e.contains("kernel")) r.Fail(l.name, "field 'kernel'", "none");
      l.stride = r.Triple(e, l.name, "stride",
                          l.kind == LayerKind::kMaxPool3d ? l.kernel : std::array<int, 3>{1, 1, 1});
      l.padding = r.Triple(e, l.name, "padding", {0, 0, 0});
    }
    if (l.kind == LayerKind::kConv3d) l.out_channels = r.Int(e, l.name, "out_channels");
    if (l.kind == LayerKind::kDense) l.out_features = r.Int(e, l.name, "out_features");
    if (l.kind == LayerKind::kLeakyReLU && e.contains("negative_slope"))
      l.negative_slope = r.Number(e, l.name, "negative_slope");
    if (l.kind == LayerKind::kDropout && e.contains("p")) l.dropout_p = r.Number(e, l.name, "p");
    if (detail::HasWeights(l.kind)) {
      // The weight shapes follow from the graph: read them in order, checking each against what is left.
      if (in_shapes.size() != 1 || (l.kind == LayerKind::kConv3d && in_shapes[0].size() != 4) ||
          (l.kind == LayerKind::kDense && in_shapes[0].size() != 1)) {
        r.Fail(l.name, l.kind == LayerKind::kConv3d ? "one C×D×H×W input" : "one flat input",
               in_shapes.empty() ? "none" : Tensor::ShapeString(in_shapes[0]));
      }
      std::vector<int> wshape =
          l.kind == LayerKind::kConv3d
              ? std::vector<int>{l.out_channels, in_shapes[0][0], l.kernel[0], l.kernel[1], l.kernel[2]}
              : std::vector<int>{l.out_features, in_shapes[0][0]};
      const bool has_bias = !e.contains("bias") || e["bias"] == true;
      const std::vector<int> bshape = {wshape[0]};
      for (const auto& [tensor, shape, what] :
           {std::tuple{&l.weight, wshape, "weight"}, std::tuple{&l.bias, bshape, "bias"}}) {
        if (std::string(what) == "bias" && !has_bias) continue;
        if (std::any_of(shape.begin(), shape.end(), [](int d) { return d < 1; })) {
          r.Fail(l.name, std::string("a ") + what + " of positive dimensions", Tensor::ShapeString(shape));
        }
        // Count in floating point against the bytes left before allocating anything: the header's sizes
        // (out_channels 1e9, a 1000³ kernel) are not to be trusted, and their product overflows integers.
        const double floats_left = static_cast<double>((bytes.size() - at) / sizeof(float));
        double floats = 1.0;
        for (int d : shape) floats *= d;
        if (floats > floats_left) {
          r.Fail(
              l.name,
              std::string(what) + " " + Tensor::ShapeString(shape) + " = " + FormatValue(floats) + " floats",
              std::to_string(static_cast<std::size_t>(floats_left)) + " (the file ends)");
        }
        Tensor t(shape);
        const std::size_t need = t.size() * sizeof(float);
        std::memcpy(t.data(), bytes.data() + at, need);
        at += need;
        *tensor = std::move(t);
      }
    }
    l.output_shape = detail::OutputShape(l, in_shapes, source);
    shapes[l.name] = l.output_shape;
    layers.push_back(std::move(l));
  }
  if (at != bytes.size()) {
    r.Fail("(file)", std::to_string(at - 16 - header_length) + " bytes of weights",
           std::to_string(bytes.size() - 16 - header_length) + " (" + std::to_string(bytes.size() - at) +
               " trailing bytes)");
  }
  const json& out = r.Field(h, "(header)", "output");
  if (!out.is_string()) r.Fail("(header)", "a string 'output'", io::detail::Brief(out));
  const std::string provenance = h.contains("provenance") ? h["provenance"].dump() : "{}";
  std::string hand, hand_sha256;
  if (h.contains("hand")) {
    if (!h["hand"].is_string()) r.Fail("(header)", "a string 'hand'", io::detail::Brief(h["hand"]));
    hand = h["hand"].get<std::string>();
  }
  if (h.contains("hand_sha256")) {
    const json& s = h["hand_sha256"];
    const bool hex =
        s.is_string() && (s.get<std::string>().empty() ||
                          (s.get<std::string>().size() == 64 &&
                           s.get<std::string>().find_first_not_of("0123456789abcdef") == std::string::npos));
    if (!hex) r.Fail("(header)", "'hand_sha256' as 64 lower-case hex digits", io::detail::Brief(s));
    hand_sha256 = s.get<std::string>();
  }
  Network net =
      Network::Build(std::move(inputs), std::move(layers), out.get<std::string>(), provenance, source);
  net.SetHand(std::move(hand), std::move(hand_sha256));
  return net;
}

}  // namespace

Network Network::Load(const std::filesystem::path& path) {
  return FromBytes(io::detail::ReadInputFile(path, std::size_t{2} << 30, ".vgnn model file"), path.string());
}

std::string Network::ToBytes() const {
  json h;
  h["format"] = kFormat;
  h["inputs"] = json::array();
  for (const InputSpec& in : inputs_) {
    json e;
    e["name"] = in.name;
    e["shape"] = in.shape;
    if (!in.mean.empty()) e["mean"] = in.mean;
    if (!in.std.empty()) e["std"] = in.std;
    h["inputs"].push_back(e);
  }
  h["layers"] = json::array();
  std::string weights;
  for (const Layer& l : layers_) {
    json e;
    e["name"] = l.name;
    e["type"] = std::string(ToString(l.kind));
    e["inputs"] = l.inputs;
    if (l.kind == LayerKind::kConv3d || l.kind == LayerKind::kMaxPool3d) {
      e["kernel"] = l.kernel;
      e["stride"] = l.stride;
      e["padding"] = l.padding;
    }
    if (l.kind == LayerKind::kConv3d) e["out_channels"] = l.out_channels;
    if (l.kind == LayerKind::kDense) e["out_features"] = l.out_features;
    if (l.kind == LayerKind::kLeakyReLU) e["negative_slope"] = l.negative_slope;
    if (l.kind == LayerKind::kDropout) e["p"] = l.dropout_p;
    if (detail::HasWeights(l.kind)) {
      e["bias"] = l.bias.size() > 0;
      weights.append(reinterpret_cast<const char*>(l.weight.data()), l.weight.size() * sizeof(float));
      if (l.bias.size())
        weights.append(reinterpret_cast<const char*>(l.bias.data()), l.bias.size() * sizeof(float));
    }
    h["layers"].push_back(e);
  }
  h["output"] = output_;
  h["provenance"] = json::parse(provenance_json_.empty() ? "{}" : provenance_json_);
  if (!hand_.empty()) {
    h["hand"] = hand_;
    h["hand_sha256"] = hand_sha256_;
  }
  const std::string header = h.dump();
  std::string out(kMagic, 4);
  const std::uint32_t version = kVersion;
  const std::uint64_t length = header.size();
  out.append(reinterpret_cast<const char*>(&version), 4);
  out.append(reinterpret_cast<const char*>(&length), 8);
  out += header;
  out += weights;
  return out;
}

void Network::Save(const std::filesystem::path& path) const {
  const std::string bytes = ToBytes();
  io::WriteBytesAtomically(path, bytes);
}

}  // namespace vhgrasp::nn
