// Mutable particle state of a DEM run, as structure of arrays (one vector per quantity) so
// that the hot loops stream through memory. Index order may change (spatial reordering);
// `id` is the stable identity of a particle.
#pragma once

#include <cstdint>
#include <vector>

namespace vmst::dem {

struct ParticleState {
  std::vector<std::uint64_t> id;
  std::vector<double> x, y, z;        // position [m]
  std::vector<double> vx, vy, vz;     // velocity [m/s]
  std::vector<double> wx, wy, wz;     // angular velocity [rad/s]
  std::vector<double> fx, fy, fz;     // force [N]
  std::vector<double> tx, ty, tz;     // torque [N m]
  std::vector<double> radius;         // [m]
  std::vector<double> mass;           // [kg]
  std::vector<double> inv_inertia;    // 1 / moment of inertia [1/(kg m^2)]
  std::vector<std::int32_t> material; // index into the material table

  std::size_t size() const { return id.size(); }
};

}  // namespace vmst::dem
