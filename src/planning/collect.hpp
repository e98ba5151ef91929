#pragma once
// Private: evaluating hypotheses in parallel while keeping the result independent of the thread count.

#include <algorithm>
#include <functional>

#include "core/parallel.hpp"
#include "vhgrasp/planning/surface_planner.hpp"

namespace vhgrasp::planning::detail {

/// Hypotheses CollectInOrder makes in parallel at a time; fixed, so the kept set does not depend on the
/// thread count.
inline constexpr int kCollectBlock = 16;

/// Whether a hypothesis with this outcome had its fingers closed (the costly step of a trial).
inline bool Closed(TrialOutcome outcome) {
  return outcome != TrialOutcome::kNoContact && outcome != TrialOutcome::kStartsInCollision &&
         outcome != TrialOutcome::kBelowObstacle;
}

/// How many hypotheses may be closed: max (0: no limit), and extra more while fewer than enough grasps are
/// kept.
struct ClosingBudget {
  int max = 0;
  int extra = 0;
  int enough = 0;
  bool Spent(int closed, int kept) const { return max > 0 && closed >= max + (kept < enough ? extra : 0); }
};

/// Runs make(i) for i in [0, count) in blocks of a fixed size, in parallel within a block, and keeps accepted
/// grasps that are distinct from those kept before (IsDistinct, with the hand's roll_period), in index order,
/// until `wanted` are kept (0: no limit) or the closing budget is spent. Every outcome is counted in
/// result.outcomes, result.attempts and result.closed, the kept grasps in result.kept_by_preshape.
/// after_block (optional) is called with each block's first index and the outcomes counted of it (duplicates
/// marked) before the next block is made: state it changes for make() changes nothing within a block, so the
/// result still does not depend on the thread count.
inline void CollectInOrder(
    int count, int wanted, const ThreadPool* pool, double min_separation_m, double min_separation_rad,
    int roll_period, const std::function<GraspTrial::Result(int)>& make, PlannerResult& result,
    const ClosingBudget& budget = {},
    const std::function<void(int, const std::vector<TrialOutcome>&)>& after_block = {}) {
  std::vector<GraspTrial::Result> block;
  std::vector<TrialOutcome> counted;
  const auto done = [&] {
    return (wanted > 0 && static_cast<int>(result.grasps.size()) >= wanted) ||
           budget.Spent(result.closed, static_cast<int>(result.grasps.size()));
  };
  for (int begin = 0; begin < count; begin += kCollectBlock) {
    if (done()) break;
    const int n = std::min(kCollectBlock, count - begin);
    block.assign(static_cast<std::size_t>(n), GraspTrial::Result{});
    vhgrasp::detail::ParallelFor(pool, n, [&](int, long long k) {
      block[static_cast<std::size_t>(k)] = make(begin + static_cast<int>(k));
    });
    counted.clear();
    for (GraspTrial::Result& r : block) {
      if (done()) break;
      ++result.attempts;
      if (Closed(r.outcome)) ++result.closed;
      if (r.outcome == TrialOutcome::kAccepted &&
          !IsDistinct(r.grasp, result.grasps, min_separation_m, min_separation_rad, roll_period)) {
        r.outcome = TrialOutcome::kDuplicate;
      }
      ++result.outcomes[std::string(ToString(r.outcome))];
      counted.push_back(r.outcome);
      if (r.outcome == TrialOutcome::kAccepted) {
        ++result.kept_by_preshape[r.grasp.preshape];
        result.grasps.push_back(std::move(r.grasp));
      }
    }
    if (after_block) after_block(begin, counted);
  }
}

}  // namespace vhgrasp::planning::detail
