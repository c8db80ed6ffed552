#include "vmst/dem/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "engine.h"

namespace vmst::dem {

Diagnostics diagnose(const Model& model, const State& state, const DiagnosticsOptions& options) {
  Diagnostics d;
  const ParticleState& p = state.particles;
  const ContactList& list = state.contacts;
  const Eigen::Vector3d g = model.integration.gravity;
  d.particles = p.size();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d v(p.vx[i], p.vy[i], p.vz[i]), w(p.wx[i], p.wy[i], p.wz[i]);
    d.kinetic_energy += 0.5 * p.mass[i] * v.squaredNorm();
    d.rotational_energy += 0.5 * w.squaredNorm() / p.inv_inertia[i];
    d.gravity_energy -= p.mass[i] * g.dot(Eigen::Vector3d(p.x[i], p.y[i], p.z[i]));
  }

  const Eigen::Vector3d length = model.domain.length();
  std::vector<Eigen::Vector3d> shift, image_velocity;
  image_offsets(model, state, shift, image_velocity);
  if (options.age_bin_width > 0) d.age_histogram.assign(options.age_bins, 0);
  const auto slabs = static_cast<std::size_t>(std::max(options.slabs, 0));
  d.touching_by_slab.assign(slabs, 0);
  d.caked_by_slab.assign(slabs, 0);
  const double bottom = model.domain.lo.y(), height = length.y();
  std::visit([&](const auto& laws) {
    for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
      for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
        const contact::History& h = list.history[k];
        if (!h.is_touching) continue;
        const std::uint32_t j = list.partner[k];
        const Eigen::Vector3d dv = Eigen::Vector3d(p.x[i], p.y[i], p.z[i]) - Eigen::Vector3d(p.x[j], p.y[j], p.z[j]) -
                                   shift[list.image[k]];
        const contact::PairKinematics kin =
            pair_kinematics(p, static_cast<std::uint32_t>(i), j, dv, dv.norm(), 0.0, image_velocity[list.image[k]]);
        d.elastic_energy += contact::elastic_energy(laws.pair(p.material[i], p.material[j]), kin, h);
        d.stress += dv * list.force[k].transpose();
        ++d.touching_pairs;
        const bool caked = options.caking_time > 0 && h.age > options.caking_time;
        if (caked) ++d.caked_pairs;
        if (slabs > 0) {
          const double y = p.y[i] - 0.5 * dv.y() - bottom;
          const double wrapped = y - height * std::floor(y / height);
          const std::size_t slab = std::min(slabs - 1, static_cast<std::size_t>(wrapped / height * static_cast<double>(slabs)));
          ++d.touching_by_slab[slab];
          if (caked) ++d.caked_by_slab[slab];
        }
        if (options.age_bin_width > 0) {
          const auto bin = static_cast<std::size_t>(h.age / options.age_bin_width);
          if (bin < d.age_histogram.size()) ++d.age_histogram[bin];
        }
      }
    std::vector<PlacedFeature> placed(model.features.size());
    for (std::size_t f = 0; f < placed.size(); ++f) placed[f] = place(model.features[f], state.walls[model.features[f].body]);
    for (std::size_t k = 0; k < list.wall_particle.size(); ++k) {
      const contact::History& h = list.wall_history[k];
      if (!h.is_touching) continue;
      const std::uint32_t i = list.wall_particle[k], f = list.wall_feature[k];
      const Eigen::Vector3d xi(p.x[i], p.y[i], p.z[i]);
      const WallGeometry geometry = wall_geometry(placed[f], xi, model.domain.is_periodic, length);
      const contact::PairKinematics kin = wall_kinematics(p, i, geometry, placed[f], 0.0);
      d.elastic_energy += contact::elastic_energy(laws.wall(p.material[i]), kin, h);
      d.stress += (xi - geometry.point) * list.wall_force[k].transpose();
      ++d.touching_walls;
    }
  }, model.laws);
  const double volume = options.volume > 0 ? options.volume
                                           : (model.domain.dimension == 2 ? length.x() * length.y() : length.prod());
  d.stress /= volume;
  d.pressure = d.stress.trace() / model.domain.dimension;
  d.coordination = p.size() ? 2.0 * static_cast<double>(d.touching_pairs) / static_cast<double>(p.size()) : 0;
  d.caked_fraction = d.touching_pairs ? static_cast<double>(d.caked_pairs) / static_cast<double>(d.touching_pairs) : 0;
  return d;
}

std::vector<std::size_t> caked_clusters(const State& state, double caking_time) {
  const ContactList& list = state.contacts;
  const std::size_t n = state.particles.size();
  // Union-find with path halving; a root's size counts its particles.
  std::vector<std::uint32_t> parent(n);
  std::vector<std::size_t> size(n, 1);
  for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<std::uint32_t>(i);
  const auto root = [&](std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
      const contact::History& h = list.history[k];
      if (!h.is_touching || !(h.age > caking_time)) continue;
      const std::uint32_t j = list.partner[k];
      std::uint32_t a = root(static_cast<std::uint32_t>(i)), b = root(j);
      if (a == b) continue;
      if (size[a] < size[b]) std::swap(a, b);
      parent[b] = a;
      size[a] += size[b];
    }
  std::vector<std::size_t> sizes;
  for (std::size_t i = 0; i < n; ++i)
    if (parent[i] == i && size[i] > 1) sizes.push_back(size[i]);  // a lone disk has no caked contact
  std::sort(sizes.begin(), sizes.end(), std::greater<>());
  return sizes;
}

double inertial_number(double shear_rate, double diameter, double pressure, double density) {
  return shear_rate * diameter / std::sqrt(pressure / density);
}

}  // namespace vmst::dem
