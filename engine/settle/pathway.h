// The pathway of one grain (paper section 11): from creation to rest.
//
//   fall --> contacts --> stable? ----------------------------------------> rest (or slide off)
//    ^          |  no supports: fall again
//    |          v
//    |     tip about the support polygon's nearest part to the CG (support_polygon.h):
//    |       one contact: pivot (eq. 7), two: hinge (eq. 8), the others lose contact
//    |          |
//    |     turn until the first new contact (rotation_sweep.h), or until the turn would carry
//    |     the grain off its support: a support whose normal turns past horizontal can no longer
//    |     push; a hinge whose CG projection passes an end needs that end to pull; the CG reaches
//    |     the bottom of its circle. Then contacts are recomputed and the loop goes on.
//    +---------- (translation and rotation alternate until the grain is stable)
//
// Translation-only scenes ("t" models) stop at the first contact, as in the paper. Contacts are
// recomputed from the geometry after every move (contact_finder.h). Every grain ends in at most
// run.max_steps moves; grains that reach the cap stay where they are and are counted as forced
// stops. A grain whose every downhill motion is blocked immediately (wedged under an overhang) is
// removed and counted (docs/pathway.md).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "boundary.h"
#include "contact_finder.h"
#include "falling_grain.h"
#include "rotation_sweep.h"
#include "settle3d/scene.h"
#include "vertical_drop.h"

namespace s3d {

enum class Outcome {
  settled,          // joins the settled store
  removed_sliding,  // stable, but its contact plane is steeper than the friction angle
  removed_jammed,   // could neither rest nor move on
};

struct PathwayResult {
  Outcome outcome = Outcome::settled;
  std::uint32_t translations = 0, rotations = 0;
  bool forced_stop = false;  // hit the step cap (kept where it stopped)
};

class Pathway {
 public:
  // trace_grain: stream index of a grain whose every move is described in the trace (set_trace).
  // The processes are the layer's (processes_of); only what they ask for is set up: no contact
  // finder nor rotation sweep for translation alone.
  Pathway(const Processes& processes, const Boundary& boundary, GridView& view, VerticalDrop& drop,
          std::optional<std::uint64_t> trace_grain = std::nullopt, KernelVariant kernels = KernelVariant::batched,
          bool sweep_first_try = true);

  PathwayResult run(FallingGrain& grain);

  // Where the traced grain's moves go, a line each (null: nowhere). The run loop keeps a grain's
  // lines with its result and hands them on when the grain is committed.
  void set_trace(std::vector<std::string>* lines) { trace_lines_ = lines; }

  // Called after every move with the grain in its new pose (tests and diagnostics: e.g. the
  // hard-case tests check each intermediate pose for interpenetration). Empty by default.
  std::function<void(const FallingGrain&)> on_move;

  // Rotation machinery, set up only for scenes with "rotation" (null otherwise).
  const RotationSweep* sweep() const { return sweep_ ? &*sweep_ : nullptr; }
  const ContactFinder* finder() const { return finder_ ? &*finder_ : nullptr; }

 private:
  struct Motion {
    RotationAxis axis;
    double max_angle = 0.0;
    double lever = 0.0;    // distance of the CG from the axis
    double descent = 0.0;  // how fast the CG goes down, mm per radian at the start
  };

  void fall(FallingGrain& grain, PathwayResult& result);
  bool pivot_motion(const FallingGrain& grain, const Contact& c, Motion& m) const;
  void finish_pivot(const FallingGrain& grain, const Contact& c, Motion& m) const;
  bool hinge_motion(const FallingGrain& grain, const Contact& c1, const Contact& c2, Motion& m) const;
  bool constrained_pivot(const FallingGrain& grain, std::size_t i, Motion& m) const;
  bool separates(const FallingGrain& grain, const Motion& m) const;
  // Turns the grain by the motion up to its first contact; false when blocked at once.
  bool try_turn(FallingGrain& grain, const Motion& m);
  double free_angle(const FallingGrain& grain, const Motion& m, double enough = -1.0);
  static double angle_to_drop(const FallingGrain& grain, const Motion& m, double drop);
  static double cg_drop(const FallingGrain& grain, const Motion& m, double angle);
  bool slides_off(const std::vector<Vec3>& points, const std::vector<int>& hull, Vec3 cg) const;
  void trace_contacts(const FallingGrain& grain, const PathwayResult& result);
  bool stopped_by_box() const;
  bool turn_the_freest(FallingGrain& grain, const std::vector<const Contact*>& supports, double size);

  const Processes processes_;
  Boundary boundary_;
  VerticalDrop& drop_;
  std::optional<ContactFinder> finder_;
  std::optional<RotationSweep> sweep_;
  ContactSet contacts_;
  TouchingPairs pairs_;
  std::optional<std::uint64_t> trace_grain_;
  bool trace_ = false;
  std::vector<std::string>* trace_lines_ = nullptr;
  void trace(const char* format, ...) __attribute__((format(printf, 2, 3)));
};

// Rotates the grain about an axis through a point by `angle` (right-handed about the direction).
void turn_grain(FallingGrain& grain, const RotationAxis& axis, double angle);

}  // namespace s3d
