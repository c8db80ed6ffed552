// One DEM time step, top to bottom (velocity Verlet with rotation):
//   1. half kick of v and w with the forces of the last step, drift of x; walls move
//   2. neighbour list rebuilt when something travelled more than the skin allows
//   3. forces: contact laws over the pair list (the law variant is visited once, the pair
//      loop is a template over the law), particle-wall contacts, gravity
//   4. second half kick; failure checks (non-finite values, overlap, particles leaving)
//
// Threads (OpenMP): each thread accumulates forces into its own buffer over a partition of the
// owners that depends only on the contact list and the thread count (balanced by list
// entries); the buffers are summed in thread order. Determinism rule: for a
// fixed thread count a run is bitwise reproducible (also across checkpoint/restart); with
// another thread count results agree to round-off only.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "vmst/dem/model.h"
#include "vmst/dem/state.h"

namespace vmst::dem {

struct Failure {
  enum class Cause { none, not_finite, overlap, left_cell };
  Cause cause = Cause::none;
  std::int64_t step = 0;          // the step that failed
  std::uint64_t particle = 0;     // stable id of the particle
  std::int64_t other = -1;        // overlap: partner's id, or -(feature index + 1) for a wall; else -1
  double value = 0;               // overlap fraction, or the offending coordinate [m]

  bool has_failed() const { return cause != Cause::none; }
  std::string message() const;
};

struct StepReport {
  bool rebuilt = false;            // the neighbour list was rebuilt in this step
  double max_overlap_fraction = 0; // largest overlap / smaller diameter (pairs and walls)
  Failure failure;
};

// Scratch space of step(), sized at construction for the State's particle count and a
// thread count; step() allocates nothing unless particles were added.
// threads = 0 chooses min(omp_get_max_threads(), one per kParticlesPerThread particles):
// small systems run on one thread, where fork/join would cost more than the work. (Session 1
// chose 4000 on a machine busy with other jobs; on a quiet one a settled bed of 2500 steps 1.4x
// faster on two threads, bench/dem_bench, and the quick preset's 3000 beads ran
// protocols/short.yaml in 367 s wall against 593 s on one.)
struct Workspace {
  static constexpr std::size_t kParticlesPerThread = 2500;
  Workspace(const Model& model, const State& state, int threads = 0);

  int threads = 1;
  double time_step = 0;  // dt used by step() [s] (IntegrationParams, or chosen from the laws)
  double collision_time = 0;  // of the stiffest contact [s]

  // Per-thread force/torque buffers, [thread][component (fx fy fz tx ty tz)][particle].
  std::vector<double> force_buffer;
  std::vector<double> wall_buffer;      // [thread][body][6]: force and torque on each body
  std::vector<double> thread_overlap;   // [thread]: largest overlap fraction
  std::vector<std::int64_t> thread_overlap_pair;  // [thread][2]: particle index, other (id or -(f+1))
  std::vector<double> thread_travel;              // [thread]: largest squared travel since the build
  std::vector<std::size_t> thread_first_bad;      // [thread]: lowest index of a particle gone bad
  // Work partition of the force loop, made for each list (ContactList::builds): thread t owns
  // the particles [owner_begin[t], owner_begin[t+1]), balanced by list entries, and the wall
  // candidates [wall_begin[t], wall_begin[t+1]); it writes its force buffer only within
  // [touched_begin[t], touched_end[t]), so that is all it zeroes and all the sum reads.
  std::vector<std::size_t> owner_begin, wall_begin, touched_begin, touched_end;
  std::int64_t partition_build = -1;  // the ContactList::builds it was made for
  std::vector<PlacedFeature> placed;    // walls placed for the current step
  std::vector<Eigen::Vector3d> image_shift;     // 27 periodic image offsets [m]
  std::vector<Eigen::Vector3d> image_velocity;  // their velocities (Lees-Edwards) [m/s]

  // Neighbour grid and list rebuild: the previous list (its histories are looked up by the
  // pair's stable ids, old_id[index]), and each thread's share of the new list (thread 0
  // writes into the list itself).
  std::vector<std::uint32_t> cell_of, cell_start, cell_items, order;
  std::vector<std::int64_t> index_of_id;
  std::vector<std::uint64_t> old_id;
  std::vector<std::uint32_t> old_offsets, old_partner, old_wall_particle, old_wall_feature;
  std::vector<contact::History> old_history, old_wall_history;
  struct ThreadList {
    std::vector<std::uint32_t> partner;
    std::vector<std::uint8_t> image;
    std::vector<contact::History> history;
    std::vector<std::uint32_t> wall_particle, wall_feature;
    std::vector<contact::History> wall_history;
  };
  std::vector<ThreadList> thread_lists;
  std::vector<std::size_t> thread_wall_start;
  std::vector<double> scratch_d;
  std::vector<std::uint64_t> scratch_id;
  std::vector<std::int32_t> scratch_i;

  // run() keeps a snapshot here every kSnapshotEvery steps (FailureParams::keep_last_good) and
  // on a failure replays from it to the last good step.
  static constexpr std::int64_t kSnapshotEvery = 64;
  State last_good;
};

// Heap memory held by a state (particles, contact list with histories, walls) and by a
// workspace (grid, per-thread buffers, carry-over scratch, the last-good copy) [bytes].
std::size_t memory_bytes(const State& state);
std::size_t memory_bytes(const Workspace& workspace);

// The shortest collision time over the particle sizes and materials present [s].
double shortest_collision_time(const Model& model, const ParticleState& particles);

// Rebuilds the neighbour and wall-candidate lists, carrying every live contact history over
// by the pair's stable ids; reorders particles in cell order every reorder_every-th build.
void build_contact_list(const Model& model, State& state, Workspace& workspace);

// Rebuilds the list and computes forces for the current positions: call once after creating
// or editing particles (State::particles), before the first step().
void refresh(const Model& model, State& state, Workspace& workspace);

StepReport step(const Model& model, State& state, Workspace& workspace);

// `steps` steps; stops at the first failure, restoring the last good state (the one the failing
// step started from) when FailureParams::keep_last_good is set. `after_step` (optional) sees
// every good step once (not the replay that restores the last good state).
struct RunReport {
  std::int64_t steps_done = 0;
  std::int64_t rebuilds = 0;
  double max_overlap_fraction = 0;
  Failure failure;
};
RunReport run(const Model& model, State& state, Workspace& workspace, std::int64_t steps,
              const std::function<void(const State&)>& after_step = {});

}  // namespace vmst::dem
