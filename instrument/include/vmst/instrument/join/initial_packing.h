// A model that starts where the measurement started (issue 9): the particles segmented in a
// session's first tomogram (centres, equivalent diameters) become the DEM's initial packing.
// Placing them in the cell: particles whose centre is outside the cell are dropped, a pair that
// overlaps by more than half the smaller diameter is one bead found twice (the smaller is
// dropped), the bed is optionally put on the lower piston face (when the tomogram's height
// origin is not the cell's), then the remaining overlaps with each other, the capillary, the
// piston face and its vanes (at angle 0, as in a new cell) are pushed apart geometrically until
// none exceeds max_overlap; beads still overlapping after max_sweeps are dropped. The DEM then
// relaxes the bed (DemCell's packing constructor).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/dem/walls.h"

namespace vmst::instrument::join {

struct InitialPackingParams {
  double max_overlap = 1e-4;        // overlap left / smaller diameter [-] (the DEM's at load: 5e-4 x50)
  double duplicate_overlap = 0.5;   // overlap / smaller diameter above which a pair is one bead [-]
  int max_sweeps = 1000;            // of the overlap resolution
  // Shift z so that the lowest beads sit on the lower piston face: for a tomogram whose height
  // origin is not the cell's. Off for vmst sessions, whose tomogram grid is in the cell's frame
  // (on, a coarse tomogram's spurious particles in the piston below the face lifted the bed).
  bool rest_on_lower_piston = false;

  std::vector<std::string> validate() const;
};

struct InitialPacking {
  analysis::ParticleTable particles;  // in the cell's frame, overlaps resolved; id: the found label
  std::size_t found = 0;              // particles segmented
  std::size_t dropped_outside = 0;    // centre outside the capillary or below the lower piston face
  std::size_t dropped_duplicate = 0;  // one bead found twice
  std::size_t dropped_unresolved = 0;  // still overlapping after max_sweeps (too large for its place)
  double z_shift = 0;                 // added to every found z [m]
  double max_shift = 0;               // largest move resolving overlaps [m]
  double max_overlap = 0;             // largest overlap left / smaller diameter [-]
  int sweeps = 0;

  std::size_t taken() const { return particles.size(); }
  std::size_t dropped() const { return dropped_outside + dropped_duplicate + dropped_unresolved; }
};

// The particles vmst analyze finds in the first tomogram of the session at `path`. Throws
// SessionError when it is not a session or holds no tomogram.
analysis::ParticleTable first_tomogram_particles(const std::string& path);

// `found` (metres, the tomogram's frame: x, y about the rotation axis) placed in the cell.
// Throws std::invalid_argument for bad parameters.
InitialPacking place_packing(const analysis::ParticleTable& found, const dem::TorsionCellGeometry& cell,
                             const InitialPackingParams& params = {});

}  // namespace vmst::instrument::join
