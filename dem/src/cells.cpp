#include "vmst/dem/cells.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace vmst::dem {
namespace {

void throw_if_invalid(const std::string& what, const std::vector<std::string>& problems) {
  if (problems.empty()) return;
  std::string text = what + ":";
  for (const auto& p : problems) text += "\n  " + p;
  throw std::invalid_argument(text);
}

double uniform(std::mt19937_64& generator) { return static_cast<double>(generator() >> 11) * 0x1.0p-53; }

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

}  // namespace

std::vector<std::string> TorsionCellParams::validate() const {
  std::vector<std::string> problems;
  for (const auto& p : geometry.validate()) problems.push_back("geometry: " + p);
  for (const auto& p : sizes.validate()) problems.push_back("sizes: " + p);
  if (particle_count == 0) problems.push_back("particle_count must be positive");
  if (!(density > 0)) problems.push_back("density must be positive");
  if (upper_piston_mass < 0) problems.push_back("upper_piston_mass must be >= 0");
  if (!(lattice_spacing >= 1)) problems.push_back("lattice_spacing must be >= 1 (of the largest diameter)");
  if (initial_speed < 0) problems.push_back("initial_speed must be >= 0");
  if (pour_speed < 0) problems.push_back("pour_speed must be >= 0");
  if (sizes.validate().empty() && geometry.cylinder_radius < 2 * sizes.largest())
    problems.push_back("the cylinder must be wider than two of the largest particles");
  return problems;
}

TorsionCell make_torsion_cell(const TorsionCellParams& params, const contact::ContactModel& laws) {
  throw_if_invalid("torsion cell", params.validate());
  TorsionCell cell;
  const std::vector<double> diameters = sample_diameters(params.sizes, params.particle_count, params.seed);
  const double d_max = *std::max_element(diameters.begin(), diameters.end());
  const double a = params.lattice_spacing * d_max;
  const TorsionCellGeometry& g = params.geometry;
  const double R = g.cylinder_radius;

  // The sieve: lattice sites inside the cylinder, layer after layer above the vanes.
  std::vector<Eigen::Vector2d> sites;
  const int half = static_cast<int>(std::floor((R - 0.6 * a) / a));
  for (int iy = -half; iy <= half; ++iy)
    for (int ix = -half; ix <= half; ++ix)
      if (std::hypot(ix * a, iy * a) <= R - 0.6 * a) sites.emplace_back(ix * a, iy * a);
  const double z0 = g.lower_z + g.vane_height + 0.6 * a;
  std::mt19937_64 generator(params.seed ^ 0x9e3779b97f4a7c15ULL);
  ParticleState& p = cell.state.particles;
  for (std::size_t k = 0; k < params.particle_count; ++k) {
    const Eigen::Vector2d& s = sites[k % sites.size()];
    const double layer = static_cast<double>(k / sites.size());
    const double jitter = 0.05 * (a - d_max);
    const Eigen::Vector3d position(s.x() + jitter * (2 * uniform(generator) - 1),
                                   s.y() + jitter * (2 * uniform(generator) - 1), z0 + layer * a);
    p.add_sphere(k, position, 0.5 * diameters[k], params.density, params.particle_material);
    p.vx.back() = params.initial_speed * (2 * uniform(generator) - 1);
    p.vy.back() = params.initial_speed * (2 * uniform(generator) - 1);
    p.vz.back() = params.initial_speed * (2 * uniform(generator) - 1) - params.pour_speed;
  }
  const double column_top = z0 + static_cast<double>((params.particle_count - 1) / sites.size()) * a + 0.5 * a;

  TorsionCellGeometry placed = g;
  placed.upper_z = std::max(g.upper_z, column_top + g.vane_height + a);
  Model& model = cell.model;
  model.laws = laws;
  model.domain.lo = Eigen::Vector3d(-R - a, -R - a, g.lower_z - a);
  model.domain.hi = Eigen::Vector3d(R + a, R + a, placed.upper_z + a);
  model.neighbor.skin = 0.1 * mean(diameters);
  model.failure.max_radius = R;
  cell.bodies = add_torsion_walls(placed, params.upper_piston_mass, model.bodies,
                                  model.features, cell.state.walls);
  throw_if_invalid("torsion cell model", model.validate(d_max));
  return cell;
}

std::vector<std::string> PlaneShearCellParams::validate() const {
  std::vector<std::string> problems;
  for (const auto& p : geometry.validate()) problems.push_back("geometry: " + p);
  for (const auto& p : sizes.validate()) problems.push_back("sizes: " + p);
  if (particle_count == 0) problems.push_back("particle_count must be positive");
  if (!(density > 0)) problems.push_back("density must be positive");
  if (!(upper_wall_mass > 0)) problems.push_back("upper_wall_mass must be positive");
  if (!(lattice_spacing >= 1)) problems.push_back("lattice_spacing must be >= 1 (of the largest diameter)");
  return problems;
}

PlaneShearCell make_plane_shear_cell(const PlaneShearCellParams& params, const contact::ContactModel& laws) {
  throw_if_invalid("plane shear cell", params.validate());
  PlaneShearCell cell;
  const std::vector<double> diameters = sample_diameters(params.sizes, params.particle_count, params.seed);
  const double d_max = *std::max_element(diameters.begin(), diameters.end());
  const double a = params.lattice_spacing * d_max;
  const PlaneShearGeometry& g = params.geometry;
  const int nx = std::max(1, static_cast<int>(std::floor(g.length_x / a)));
  const int ny = std::max(1, static_cast<int>(std::floor(g.length_y / a)));
  const double ax = g.length_x / nx, ay = g.length_y / ny;
  const double z0 = g.lower_z + g.vane_height + 0.6 * a;
  const std::size_t per_layer = static_cast<std::size_t>(nx) * ny;
  const double column_top = z0 + static_cast<double>((params.particle_count - 1) / per_layer) * a + 0.5 * a;
  if (column_top + g.vane_height > g.upper_z)
    throw std::invalid_argument("plane shear cell: " + std::to_string(params.particle_count) +
                                " particles do not fit below upper_z on the lattice");
  std::mt19937_64 generator(params.seed ^ 0x9e3779b97f4a7c15ULL);
  ParticleState& p = cell.state.particles;
  for (std::size_t k = 0; k < params.particle_count; ++k) {
    const std::size_t in_layer = k % per_layer;
    const double jitter = 0.05 * (std::min(ax, ay) - d_max);
    const Eigen::Vector3d position((static_cast<double>(in_layer % nx) + 0.5) * ax + jitter * (2 * uniform(generator) - 1),
                                   (static_cast<double>(in_layer / nx) + 0.5) * ay + jitter * (2 * uniform(generator) - 1),
                                   z0 + static_cast<double>(k / per_layer) * a);
    p.add_sphere(k, position, 0.5 * diameters[k], params.density, params.particle_material);
  }
  Model& model = cell.model;
  model.laws = laws;
  model.integration.gravity = Eigen::Vector3d::Zero();
  model.domain.lo = Eigen::Vector3d(0, 0, g.lower_z - a);
  model.domain.hi = Eigen::Vector3d(g.length_x, g.length_y, g.upper_z + (g.upper_z - g.lower_z));
  model.domain.is_periodic = {true, true, false};
  model.neighbor.skin = 0.1 * mean(diameters);
  cell.bodies = add_plane_shear_walls(g, params.upper_wall_mass, model.bodies, model.features,
                                      cell.state.walls);
  throw_if_invalid("plane shear cell model", model.validate(d_max));
  return cell;
}

std::vector<std::string> BedParams::validate() const {
  std::vector<std::string> problems;
  if (nx < 3 || ny < 3 || nz < 1) problems.push_back("nx, ny must be >= 3 and nz >= 1");
  if (!(spacing >= 1)) problems.push_back("spacing must be >= 1 (of the largest diameter)");
  for (const auto& p : sizes.validate()) problems.push_back("sizes: " + p);
  if (!(density > 0)) problems.push_back("density must be positive");
  if (!(gravity >= 0)) problems.push_back("gravity must be >= 0");
  return problems;
}

Bed make_bed(const BedParams& params, const contact::ContactModel& laws) {
  throw_if_invalid("bed", params.validate());
  Bed bed;
  const std::size_t n = static_cast<std::size_t>(params.nx) * params.ny * params.nz;
  const std::vector<double> diameters = sample_diameters(params.sizes, n, params.seed);
  const double a = params.spacing * params.sizes.largest();
  std::mt19937_64 generator(params.seed ^ 0x9e3779b97f4a7c15ULL);
  // Jitter within a quarter of the gap per coordinate: no two spheres overlap at the start.
  const double jitter = 0.25 * (a - params.sizes.largest());
  std::size_t k = 0;
  for (int iz = 0; iz < params.nz; ++iz)
    for (int iy = 0; iy < params.ny; ++iy)
      for (int ix = 0; ix < params.nx; ++ix, ++k) {
        const Eigen::Vector3d site((ix + 0.5) * a, (iy + 0.5) * a, (iz + 0.5) * a + 0.5 * a);
        const Eigen::Vector3d shake(2 * uniform(generator) - 1, 2 * uniform(generator) - 1, 2 * uniform(generator) - 1);
        bed.state.particles.add_sphere(k, site + jitter * shake, 0.5 * diameters[k], params.density);
      }
  Model& model = bed.model;
  model.laws = laws;
  model.integration.gravity = Eigen::Vector3d(0, 0, -params.gravity);
  model.domain.lo = Eigen::Vector3d(0, 0, -a);
  model.domain.hi = Eigen::Vector3d(params.nx * a, params.ny * a, (params.nz + 2) * a * 1.5);
  model.domain.is_periodic = {true, true, false};
  model.neighbor.skin = 0.1 * params.sizes.smallest();
  model.bodies.push_back({.name = "floor"});
  WallFeature floor;
  floor.kind = WallFeature::Kind::plane;
  model.features.push_back(floor);
  bed.state.walls.assign(1, WallState{});
  throw_if_invalid("bed model", model.validate(params.sizes.largest()));
  return bed;
}

RunReport settle(const Model& model, State& state, Workspace& workspace, std::int64_t max_steps,
                 double kinetic_energy_per_particle, std::int64_t check_every) {
  RunReport total;
  while (total.steps_done < max_steps) {
    const RunReport r = run(model, state, workspace, std::min(check_every, max_steps - total.steps_done));
    total.steps_done += r.steps_done;
    total.rebuilds += r.rebuilds;
    total.max_overlap_fraction = std::max(total.max_overlap_fraction, r.max_overlap_fraction);
    if (r.failure.has_failed()) {
      total.failure = r.failure;
      break;
    }
    const ParticleState& p = state.particles;
    double kinetic = 0;
    for (std::size_t i = 0; i < p.size(); ++i) kinetic += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    if (kinetic < kinetic_energy_per_particle * static_cast<double>(p.size())) break;
  }
  return total;
}

}  // namespace vmst::dem
