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

// The first frame's particles followed through the links: one table per frame, rows and ids as
// in frames[0], each row where its chain of links reaches in that frame (x, y, z NaN from the
// first frame its link is lost on; radius and material of the particle found there).
std::vector<ParticleTable> follow_first_frame(std::span<const ParticleTable> frames, std::span<const Links> links);

// Two sets of frames of the same beads, matched by id (a model started from a measured packing
// against the measurement): per frame, over the beads known in both.
struct FrameComparison {
  std::size_t compared = 0;          // beads with finite positions in both
  double median_distance = 0;        // |a - b| [m]
  double p90_distance = 0;           // its 90th percentile [m]
  // Over the beads known in both also in frame 0: the displacement since frame 0, the RMS of its
  // difference between a and b, and of a's own (the scale the difference is read against) [m].
  std::size_t displaced = 0;
  double displacement_difference_rms = 0;
  double displacement_rms = 0;
};
// a and b hold the same number of frames; ids unique within a frame. Throws std::invalid_argument.
std::vector<FrameComparison> compare_by_id(std::span<const ParticleTable> a, std::span<const ParticleTable> b);

}  // namespace vmst::analysis
