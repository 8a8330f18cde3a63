// Cooperative pursuit by Voronoi-cell area minimisation: the pursuers of one evader shrink the region the
// evader can reach before any of them, instead of chasing it. After Zhou, Zhang, Ding, Huang, Stipanovic &
// Tomlin, "Cooperative pursuit with Voronoi partitions", Automatica 72:64-72, 2016: with pursuers as fast as
// the evader in a bounded convex arena, the evader's Voronoi cell is exactly the set of points it reaches
// first; every pursuer that shares a cell edge with it moves toward the midpoint (centroid) of that shared
// edge, which decreases the cell's area whatever the evader does, until the cell -- and the evader's room --
// collapses. The arena's walls bound the cell, so the law herds the evader against them. Here the cell is
// taken in the horizontal plane (the arena square); the pursuers match the evader's altitude.
#pragma once

#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::policy {

struct VoronoiParams {
  /// Below this distance to its evader a pursuer stops shrinking the cell and homes on the evader (the
  /// endgame below) (m). The defaults are the calibrated ones (docs/design.md "Hard scenarios").
  double handover_m = 800;
  /// The evader's position used for the cell is extrapolated this far ahead at its current velocity (s);
  /// 0 = where it is (Zhou et al.).
  double lead_s = 0;
  /// The cell is clipped to the arena square shrunk by this on every side (m): 0 = the arena the evader
  /// may use (|x|, |y| <= arena.half_width_m).
  double wall_inset_m = 0;
  /// The endgame within handover_m: proportional navigation (pure PN, nav_constant) at the nearest evader
  /// (`endgame=pn`, the default), or the evader's constant-velocity intercept point (`endgame=intercept`).
  bool endgame_pn = true;
  double nav_constant = 3;
  /// `guide=assign`: as the base of a learned residual (policy/residual.h), the learner's action does not add
  /// to the rule's but biases the assignment: pursuer i's action component k (k < 3) in [-1, 1], times the
  /// residual scale and the arena's half width, is subtracted from its distance to its (k+1)-th nearest live
  /// evader when the pairs are ordered (a positive value draws it there). Alone (`eval --policy`) the guide
  /// is zero: the plain rule.
  bool guide_assign = false;
};

/// The evader's horizontal Voronoi cell against `n` pursuers: the convex polygon of points of the square
/// |x|, |y| <= half_width closer to `e` than to every p[i] (x, y), as vertices in counter-clockwise order.
/// label[k] names the source of the edge from vertex k to vertex k+1 (cyclic): i for pursuer i's bisector,
/// -1 for a wall. Returns the vertex count (0 if empty; at most 4 + n). The arrays hold 4 + n entries.
int VoronoiCell(const double* e, const double (*p)[2], int n, double half_width, double (*vertex)[2], int* label);

/// Writes num_pursuers * kActionDim actions for one env, at maximum speed:
/// 1. Assignment: every live pursuer gets a live evader, nearest first (pairs in order of distance, ties by
///    index), at most ceil(pursuers / evaders) per evader (as the encircle rule).
/// 2. Per evader: its Voronoi cell against its pursuers (VoronoiCell, in the arena shrunk by wall_inset_m,
///    the evader at its lead_s prediction). A pursuer sharing an edge aims horizontally at that edge's
///    midpoint and vertically at the evader's altitude; a pursuer without an edge aims at the evader's
///    intercept point; within handover_m of its evader a pursuer flies the endgame (PN or intercept).
/// Through a lossy channel every pursuer plans on its own picture of the team (PursuitEnv::TeammateState) and
/// flies its own part. Deterministic; fixed-size arrays only.
/// `guide` (num_pursuers * kActionDim, with `scale`): the assignment bias of VoronoiParams::guide_assign; null:
/// none.
void VoronoiActions(const env::PursuitEnv& env, const VoronoiParams& params, float* actions,
                    const float* guide = nullptr, double scale = 0);

/// `uavpursuit eval --policy voronoi` (parameters voronoi:handover_m=..,lead_s=..,
/// wall_inset_m=..,endgame=pn|intercept,nav_constant=..).
class VoronoiPolicy : public StateRulePolicy {
 public:
  explicit VoronoiPolicy(const VoronoiParams& params = {});
  std::unique_ptr<PursuerPolicy> Clone() const override { return std::make_unique<VoronoiPolicy>(params_); }
  std::string name() const override { return "voronoi"; }
  const VoronoiParams& params() const { return params_; }
  bool guided() const override { return params_.guide_assign; }
  void ActGuided(const env::PursuitEnv& env, const float* guide, double scale, float* actions) const override {
    VoronoiActions(env, params_, actions, guide, scale);
  }

 private:
  void ActOne(const env::PursuitEnv& env, float* actions) const override { VoronoiActions(env, params_, actions); }
  VoronoiParams params_;
};

}  // namespace uavpursuit::policy
