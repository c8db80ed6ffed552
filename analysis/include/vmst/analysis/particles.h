// A table of particles as analysis/ sees them: found in a tomogram, or the ground truth
// handed over as plain data (DESIGN.md section 2). Lengths in metres.
#pragma once

#include <cstdint>
#include <vector>

namespace vmst::analysis {

struct ParticleTable {
  std::vector<std::int64_t> id;        // stable identity (truth) or label (segmentation)
  std::vector<double> x, y, z;         // centre [m]
  std::vector<double> radius;          // equivalent radius [m]
  std::vector<std::int32_t> material;  // material index (truth); -1 when unknown

  std::size_t size() const { return id.size(); }
};

}  // namespace vmst::analysis
