#pragma once
/// \file
/// Seeded procedural training objects: primitives and composites shaped like household objects.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::sim {

/// The shapes the generator makes.
enum class ObjectKind {
  kBox,           ///< a box with slightly rounded edges
  kFlatBox,       ///< a thin box (cereal, candy box)
  kCylinder,      ///< a can
  kSphere,        ///< a ball
  kEllipsoid,     ///< a fruit-like ellipsoid
  kSuperquadric,  ///< Barr's superellipsoid: from box-like to star-like
  kBottle,        ///< body, conical shoulder, neck and cap
  kMug,           ///< a hollow cylinder with a bottom and a handle
  kSprayBottle,   ///< a flat body, neck, trigger head with nozzle and trigger
  kDrill,         ///< a T-shaped power-drill-like tool: grip, barrel, chuck and battery block
};
std::string_view ToString(ObjectKind kind);
/// Parses the ToString spelling ("box", "flat_box", "spray_bottle", ...); throws InvalidArgument otherwise.
ObjectKind ParseObjectKind(std::string_view text);
/// Every kind, in declaration order.
std::vector<ObjectKind> AllObjectKinds();

/// One generated object. The mesh stands upright in its own frame: z up, the bottom at z = 0, centred on
/// the z axis (approximately, for the asymmetric composites).
struct GeneratedObject {
  std::string name;  ///< "<kind>_<index>", e.g. "mug_007"
  ObjectKind kind = ObjectKind::kBox;
  int index = 0;
  std::vector<std::pair<std::string, double>> dimensions_m;  ///< the shape's parameters [m] (exponents: 1)
  TriangleMesh mesh;                                         ///< closed, outward-facing, one component [m]
};

/// Makes objects from a seed: object i of seed s is always the same, whatever else is generated and on how
/// many threads. Every shape is a signed-distance field (unions and differences of exact primitive
/// distances, after Quílez), meshed by meshing::MarchingCubes at a resolution tied to the object's size and
/// decimated to a face budget; the result is checked to be watertight. Dimensions are in graspable ranges:
/// every object's largest side lies in 2–25 cm. Const and thread-safe.
class ObjectGenerator {
 public:
  struct Options {
    /// The kinds to draw from, uniformly; empty: all.
    std::vector<ObjectKind> kinds;
    /// Marching-cubes grid spacing [m]; 0: the largest side / 25 or the thinnest part (a mug's wall) / 2.5,
    /// whichever is finer, within [1.5, 5] mm.
    double resolution_m = 0.0;
    /// Face budget of each mesh (meshing::Decimate), ≥ 100.
    int max_faces = 6000;

    void Validate() const;
  };

  ObjectGenerator();
  explicit ObjectGenerator(Options options);
  const Options& options() const { return options_; }

  /// Object `index` of `seed` (its kind drawn from Options::kinds).
  GeneratedObject Generate(std::uint64_t seed, int index) const;
  /// Object `index` of `seed` with its kind forced (dimensions still from the seed).
  GeneratedObject Generate(std::uint64_t seed, int index, ObjectKind kind) const;
  /// Objects first … first+count−1 of seed, in order, one per item of pool (none: the calling thread; a long
  /// run goes in chunks). Results do not depend on the pool.
  std::vector<GeneratedObject> GenerateMany(int first, int count, std::uint64_t seed,
                                            const ThreadPool* pool = nullptr) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::sim
