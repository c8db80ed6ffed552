#include "vmst/dem/state.h"

#include <algorithm>
#include <cmath>

namespace vmst::dem {
namespace {

template <typename T>
void permute_one(std::vector<T>& values, std::span<const std::uint32_t> order, std::vector<T>& scratch) {
  scratch.resize(values.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = values[order[k]];
  values.swap(scratch);
}

}  // namespace

void ParticleState::add_sphere(std::uint64_t stable_id, const Eigen::Vector3d& position, double sphere_radius,
                               double density, std::int32_t material_index) {
  const double m = density * 4.0 / 3.0 * M_PI * sphere_radius * sphere_radius * sphere_radius;
  id.push_back(stable_id);
  x.push_back(position.x()), y.push_back(position.y()), z.push_back(position.z());
  x_ref.push_back(position.x()), y_ref.push_back(position.y()), z_ref.push_back(position.z());
  for (auto* v : {&vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz}) v->push_back(0.0);
  radius.push_back(sphere_radius);
  mass.push_back(m);
  inv_inertia.push_back(1.0 / (0.4 * m * sphere_radius * sphere_radius));
  material.push_back(material_index);
}

void ParticleState::permute(std::span<const std::uint32_t> order, std::vector<double>& scratch_d,
                            std::vector<std::uint64_t>& scratch_id, std::vector<std::int32_t>& scratch_i) {
  permute_one(id, order, scratch_id);
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &mass,
                  &inv_inertia, &x_ref, &y_ref, &z_ref})
    permute_one(*v, order, scratch_d);
  permute_one(material, order, scratch_i);
}

std::uint64_t ParticleState::max_id() const { return id.empty() ? 0 : *std::max_element(id.begin(), id.end()); }

}  // namespace vmst::dem
