// Particle linking between tomograms (chapter 2.2): Crocker-Grier minimal sum of squared
// displacements, or of squared distances to predicted positions for large steps. Candidates
// beyond the search radius are discarded; every connected sub-network of the remaining
// candidate graph is solved exactly (successive shortest augmenting paths with potentials, a
// sparse Hungarian method), whatever its size: nothing is dropped or approximated.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "vmst/analysis/particles.h"

namespace vmst::analysis {

struct LinkParams {
  double search_radius = 15e-6;  // R: a link longer than R is never made; unlinked costs R^2 [m]
  std::vector<std::string> validate() const;
};

// Result of linking frame a to frame b: for each row of a, the row of b it continues as, or -1.
struct Links {
  std::vector<std::int64_t> target;
  std::size_t linked = 0;          // rows of a with a target
  std::size_t subnets = 0;         // connected sub-networks with more than one candidate
  std::size_t largest_subnet = 0;  // rows + columns of the largest one
  double cost = 0.0;               // objective: sum of d^2 over links + R^2 per unlinked row [m^2]
  // Tracking efficiency as in the chapter: linked / particles found in frame a.
  double efficiency() const { return target.empty() ? 0.0 : double(linked) / double(target.size()); }
};

// Links `from` (current or predicted positions of frame a) to `to` (frame b).
Links link_frames(const ParticleTable& from, const ParticleTable& to, const LinkParams& params);

// Tracks over all frames in a trackpy-style long table: one row per (frame, particle).
struct Tracks {
  std::vector<std::int32_t> frame;
  std::vector<std::int64_t> particle;   // stable track id, 0-based, in order of first appearance
  std::vector<std::int64_t> detection;  // row in that frame's table
  std::vector<double> x, y, z;          // [m]
  std::size_t size() const { return frame.size(); }
  // Track id of every row of every frame: ids[f][row], -1 never happens (each detection is on a track).
  std::vector<std::vector<std::int64_t>> ids;
};

// Chains the per-step links (links[f] joins frame f to f+1) into tracks with stable ids.
Tracks build_tracks(std::span<const ParticleTable> frames, std::span<const Links> links);

}  // namespace vmst::analysis
