#pragma once
/// \file
/// S6: the scoring interface (design §1, §3 `scoring`). A scorer gives every S5 survivor a score, higher is
/// better; S7 ranks by it. The baseline is the paper's comparison score; the network scorer (the 3D CNN on
/// grasp-aligned voxel views) plugs in behind the same interface once a trained model exists.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/gpis/gpis.hpp"

namespace vhgrasp::scoring {

/// The scoring methods a pipeline can be built with. The evaluation's `oracle` is not one of them: it needs
/// the true mesh, which no scorer sees (eval::Method).
enum class Method {
  kBaseline,  ///< the planner's own wrench-space quality on the estimated mesh (the paper's baseline)
  kNetwork,   ///< the 3D CNN on grasp-aligned voxel views (needs a trained model)
};
/// "baseline" or "dnn": the spelling of CLI flags, JSON and CSV files.
std::string_view ToString(Method method);
/// Parses "baseline" or "dnn"; throws InvalidArgument otherwise.
Method ParseMethod(std::string_view text);

/// What a scorer may look at besides the grasps: the estimate S3 made, all in the scene frame W. The
/// references must outlive the Score call.
struct ScoringContext {
  const gpis::Model& model;                ///< the fitted GPIS (visual points and touches)
  const TriangleMesh& mesh_W;              ///< its marching-cubes surface
  const PointCloud& object_W;              ///< every segmented object point (with normals)
  const std::vector<Contact>& contacts_W;  ///< the touches
  /// The caller's workers for the scorer's loops (none: the calling thread); scores do not depend on it.
  const ThreadPool* pool = nullptr;
};

/// S6. Implementations are const and thread-safe.
class Scorer {
 public:
  virtual ~Scorer() = default;
  virtual Method method() const = 0;
  /// One score per grasp (grasps in W, as S5 keeps them), in the same order; higher is better.
  virtual std::vector<double> Score(const std::vector<Grasp>& grasps,
                                    const ScoringContext& context) const = 0;
};

/// The paper's baseline ("the planner's own score on the GPIS mesh"): each grasp's ε (Ferrari–Canny L1) as
/// the planner computed it on the estimated mesh. Stateless.
class BaselineScorer final : public Scorer {
 public:
  Method method() const override { return Method::kBaseline; }
  std::vector<double> Score(const std::vector<Grasp>& grasps, const ScoringContext& context) const override;
};

/// The baseline scorer. kNetwork needs a model: MakeScorer(method, model) (scoring/grasp_network.hpp);
/// here it throws InvalidArgument saying so.
std::unique_ptr<Scorer> MakeScorer(Method method);

/// Writes scores into the grasps' `score` and sorts them best first; ties keep their order (stable), so the
/// ranking is deterministic. Throws InvalidArgument when the counts differ.
void ApplyScoresAndRank(std::vector<Grasp>& grasps, const std::vector<double>& scores);

}  // namespace vhgrasp::scoring
