#pragma once
/// \file
/// S2 loop: k touches, the GPIS refitted after each (Ottenhaus et al. 2019, §III-B).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/exploration/touch_planner.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"

namespace vhgrasp::exploration {

/// Carries out one touch: moves a probe toward target along its approach and returns the contact, or
/// nothing when it touched nothing (a miss). A simulator (sim::TouchSimulator) or a robot driver.
using TouchFunction = std::function<std::optional<Contact>(const TouchTarget& target)>;

/// One target tried.
struct TouchAttempt {
  int touch = 0;  ///< 0-based index of the touch it was for
  TouchTarget target;
  std::optional<Contact> contact;  ///< as the touch function reported it (normal included); empty: missed
};

struct ExplorationResult {
  std::vector<Contact> contacts;       ///< the touches made, in order (normals only if use_contact_normals)
  std::vector<TouchAttempt> attempts;  ///< every target tried, hits and misses
  std::optional<gpis::Model> model;    ///< the GPIS fitted on everything, after the last touch
  TriangleMesh mesh;               ///< its marching-cubes surface (no variance: no touch is planned on it)
  Timings timings;                 ///< "fit", "mesh", "plan", "touch" summed over the loop [ms]
  std::vector<std::string> notes;  ///< why fewer touches were made than asked, if so
  int misses() const;
  std::string Report() const;
};

/// Runs k touches: fit → mesh → plan targets → try them in rank order until one touches (at most
/// max_attempts_per_touch) → add the contact → refit. Stops early, with a note, when no target qualifies or
/// every attempt missed. Const and thread-safe (the touch function is called from the calling thread).
class TouchExplorer {
 public:
  struct Options {
    /// Touches wanted, in [0, 20]; the paper uses 0–5.
    int touches = 0;
    /// Targets tried per touch before giving up.
    int max_attempts_per_touch = 5;
    /// Give the GPIS the contacts' normals when the touch function reports them (a simulator knows the true
    /// one; a robot sensing contacts with a wrist force-torque sensor does not): off by default.
    bool use_contact_normals = false;
    TouchPlanner::Options planner;
    gpis::Gpis::Options gpis;
    /// The surface the targets are taken from. 7 mm instead of marching cubes' 5 mm halves the cost of
    /// each refit's meshing; targets are kept 2 cm apart anyway.
    meshing::MarchingCubes::Options meshing = [] {
      meshing::MarchingCubes::Options m;
      m.resolution_m = 0.007;
      return m;
    }();
    /// Called after every fit with the number of touches so far, the model and its mesh (for example to
    /// measure how the estimate improves; the mesh has the GP variance when a touch is planned on it);
    /// optional.
    std::function<void(int touches, const gpis::Model& model, const TriangleMesh& mesh)> on_fit;

    void Validate() const;
  };

  TouchExplorer();
  explicit TouchExplorer(Options options);
  const Options& options() const { return options_; }

  /// visual: the GP's visual observations (points with outward normals); observed: every observed object
  /// point (the planner's "seen" test; may be the same cloud); earlier: contacts known before; all in one
  /// frame with sensor_origin and the table plane (n up); free_space: outside observations every fit takes
  /// (perception::SegmentedScene::free_space_W); completion: guessed surface points every fit takes
  /// (perception::SegmentedScene::completion_W, gpis::Gpis::Fit's completion); pool: runs the meshing's GPIS
  /// evaluations (none: the calling thread; nothing depends on it). Throws what gpis::Gpis::Fit throws.
  ExplorationResult Run(const PointCloud& visual, const PointCloud& observed,
                        const Eigen::Vector3d& sensor_origin,
                        const std::optional<Eigen::Vector4d>& table_plane,
                        const std::vector<Contact>& earlier, const TouchFunction& touch,
                        const std::vector<gpis::FreeSpacePoint>& free_space = {},
                        const PointCloud& completion = {}, const ThreadPool* pool = nullptr) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::exploration
