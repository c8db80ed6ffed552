#include "vmst/instrument/join/initial_packing.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include "vmst/instrument/join/round_trip.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::join {
namespace {

// Pairs of particles closer than the sum of their radii, from a uniform grid of cells as wide
// as the largest diameter (each pair once, i < j).
class PairGrid {
 public:
  explicit PairGrid(const analysis::ParticleTable& p) : p_(p) {
    for (double r : p.radius) cell_ = std::max(cell_, 2 * r);
  }
  template <typename F>
  void for_each_overlap(F&& f) {
    cells_.clear();
    for (std::size_t i = 0; i < p_.size(); ++i) cells_[key(index(p_.x[i]), index(p_.y[i]), index(p_.z[i]))].push_back(i);
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const std::int64_t cx = index(p_.x[i]), cy = index(p_.y[i]), cz = index(p_.z[i]);
      for (std::int64_t dz = -1; dz <= 1; ++dz)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dx = -1; dx <= 1; ++dx) {
            const auto it = cells_.find(key(cx + dx, cy + dy, cz + dz));
            if (it == cells_.end()) continue;
            for (std::size_t j : it->second) {
              if (j <= i) continue;
              const double ex = p_.x[j] - p_.x[i], ey = p_.y[j] - p_.y[i], ez = p_.z[j] - p_.z[i];
              const double distance = std::sqrt(ex * ex + ey * ey + ez * ez);
              const double overlap = p_.radius[i] + p_.radius[j] - distance;
              if (overlap > 0) f(i, j, overlap, distance);
            }
          }
    }
  }

 private:
  std::int64_t index(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  static std::int64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (x & 0x1fffff) | ((y & 0x1fffff) << 21) | ((z & 0x1fffff) << 42);
  }
  const analysis::ParticleTable& p_;
  double cell_ = 0;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

// A bead crossing vane k of the lower piston (at angle 0, as in a new cell) is moved out of the
// vane's bounding box (dem::vane_outline: a pointed vane lies within it, so a bead out of the
// box is out of the vane) along
// the line from the box's nearest point, or, with its centre inside, out of the nearest face.
// Returns the overlap it had [m].
double out_of_vane(const dem::TorsionCellGeometry& g, int k, double& x, double& y, double& z, double radius) {
  const double angle = 2 * M_PI * k / g.vane_count, c = std::cos(angle), s = std::sin(angle);
  const dem::VaneOutline vane = dem::vane_outline(g);
  const double u = c * x + s * y, v = -s * x + c * y, w = z - g.lower_z;  // radial, tangential, height
  const double lo[3] = {vane.inner_radius, -0.5 * vane.thickness, 0};
  const double hi[3] = {vane.tip_radius, 0.5 * vane.thickness, vane.height};
  double q[3] = {u, v, w}, nearest[3];
  for (int a = 0; a < 3; ++a) nearest[a] = std::clamp(q[a], lo[a], hi[a]);
  const double d[3] = {q[0] - nearest[0], q[1] - nearest[1], q[2] - nearest[2]};
  const double distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (distance >= radius) return 0;
  double overlap = radius - distance;
  if (distance > 0) {
    for (int a = 0; a < 3; ++a) q[a] = nearest[a] + d[a] * radius / distance;
  } else {
    // Inside: through the nearest of the faces a bead can leave by (the sides, the top).
    const double out[3] = {hi[1] - q[1], q[1] - lo[1], hi[2] - q[2]};
    const int best = static_cast<int>(std::min_element(out, out + 3) - out);
    overlap = radius + out[best];
    if (best == 0) q[1] = hi[1] + radius;
    if (best == 1) q[1] = lo[1] - radius;
    if (best == 2) q[2] = hi[2] + radius;
  }
  x = c * q[0] - s * q[1];
  y = s * q[0] + c * q[1];
  z = q[2] + g.lower_z;
  return overlap;
}

analysis::ParticleTable keep(const analysis::ParticleTable& p, const std::vector<bool>& kept) {
  analysis::ParticleTable out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!kept[i]) continue;
    out.id.push_back(p.id[i]);
    out.x.push_back(p.x[i]), out.y.push_back(p.y[i]), out.z.push_back(p.z[i]);
    out.radius.push_back(p.radius[i]);
    out.material.push_back(p.material.empty() ? 0 : p.material[i]);
  }
  return out;
}

}  // namespace

std::vector<std::string> InitialPackingParams::validate() const {
  std::vector<std::string> problems;
  if (!(max_overlap > 0 && max_overlap < duplicate_overlap)) problems.push_back("max_overlap must be in (0, duplicate_overlap)");
  if (!(duplicate_overlap > 0 && duplicate_overlap <= 1)) problems.push_back("duplicate_overlap must be in (0, 1]");
  if (max_sweeps <= 0) problems.push_back("max_sweeps must be positive");
  return problems;
}

analysis::ParticleTable first_tomogram_particles(const std::string& path) {
  const SessionInfo info = read_session_info(path);
  const SessionImaging imaging = session_imaging(info, path);
  for (const StepSummary& s : info.steps)
    if (!s.tomogram_dims.empty()) return segment_step(imaging, path, s.index).particles;
  throw SessionError(path + ": the session holds no tomogram to start from");
}

InitialPacking place_packing(const analysis::ParticleTable& found, const dem::TorsionCellGeometry& cell,
                             const InitialPackingParams& params) {
  if (const auto problems = params.validate(); !problems.empty()) {
    std::string text = "initial packing parameters:";
    for (const auto& p : problems) text += " " + p + ";";
    throw std::invalid_argument(text);
  }
  InitialPacking result;
  result.found = found.size();
  const double wall = cell.cylinder_radius, face = cell.lower_z;

  // The bed on the lower piston face: the lowest twentieth of the beads' bottoms (those resting
  // on the face between the vanes), their median, is put at the face.
  if (params.rest_on_lower_piston && found.size() > 0) {
    std::vector<double> bottom(found.size());
    for (std::size_t i = 0; i < found.size(); ++i) bottom[i] = found.z[i] - found.radius[i];
    std::sort(bottom.begin(), bottom.end());
    const std::size_t lowest = std::max<std::size_t>(1, found.size() / 20);
    result.z_shift = face - bottom[(lowest - 1) / 2];
  }
  std::vector<bool> kept(found.size());
  for (std::size_t i = 0; i < found.size(); ++i) {
    const bool inside = std::hypot(found.x[i], found.y[i]) < wall && found.z[i] + result.z_shift > face &&
                        found.radius[i] > 0 && found.radius[i] < wall;
    kept[i] = inside;
    result.dropped_outside += !inside;
  }
  analysis::ParticleTable p = keep(found, kept);
  for (double& z : p.z) z += result.z_shift;

  // One bead found twice: the smaller of a deeply overlapping pair goes.
  kept.assign(p.size(), true);
  PairGrid grid(p);
  grid.for_each_overlap([&](std::size_t i, std::size_t j, double overlap, double) {
    if (!kept[i] || !kept[j]) return;
    if (overlap > params.duplicate_overlap * 2 * std::min(p.radius[i], p.radius[j])) {
      kept[p.radius[i] < p.radius[j] ? i : j] = false;
      ++result.dropped_duplicate;
    }
  });
  p = keep(p, kept);

  // Overlaps pushed apart, half each along the line of centres (Gauss-Seidel sweeps), and
  // beads moved off the capillary wall and the piston face.
  const analysis::ParticleTable start = p;
  PairGrid pairs(p);
  // Returns the largest overlap with a wall the bead had / its diameter.
  auto onto_walls = [&](std::size_t i) {
    const double r = std::hypot(p.x[i], p.y[i]), limit = wall - p.radius[i];
    double overlap = std::max({0.0, r - limit, face + p.radius[i] - p.z[i]});
    if (r > limit && r > 0) p.x[i] *= limit / r, p.y[i] *= limit / r;
    p.z[i] = std::max(p.z[i], face + p.radius[i]);
    for (int k = 0; k < cell.vane_count; ++k)
      overlap = std::max(overlap, out_of_vane(cell, k, p.x[i], p.y[i], p.z[i], p.radius[i]));
    return overlap / (2 * p.radius[i]);
  };
  for (result.sweeps = 0; result.sweeps < params.max_sweeps; ++result.sweeps) {
    // Walls first (a bead in the pocket between two vanes' inner ends goes back and forth
    // between them until it fits), then the pairs.
    double worst = 0;
    for (std::size_t i = 0; i < p.size(); ++i) worst = std::max(worst, onto_walls(i));
    pairs.for_each_overlap([&](std::size_t i, std::size_t j, double overlap, double distance) {
      const double smaller = 2 * std::min(p.radius[i], p.radius[j]);
      worst = std::max(worst, overlap / smaller);
      if (overlap <= params.max_overlap * smaller) return;
      // A little past contact, so the pair does not come back at the next sweep's round-off.
      const double push = 0.5 * (overlap + 0.5 * params.max_overlap * smaller) / std::max(distance, 1e-12 * smaller);
      const double ex = (p.x[j] - p.x[i]) * push, ey = (p.y[j] - p.y[i]) * push, ez = (p.z[j] - p.z[i]) * push;
      p.x[i] -= ex, p.y[i] -= ey, p.z[i] -= ez;
      p.x[j] += ex, p.y[j] += ey, p.z[j] += ez;
    });
    if (worst <= params.max_overlap) break;
  }
  // Beads the sweeps could not fit (a coarse tomogram's diameters too large for their place)
  // are dropped: with the walls, or the smaller of a pair.
  kept.assign(p.size(), true);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double x = p.x[i], y = p.y[i], z = p.z[i];
    double overlap = std::max({0.0, std::hypot(x, y) + p.radius[i] - wall, face + p.radius[i] - z});
    for (int k = 0; k < cell.vane_count; ++k) overlap = std::max(overlap, out_of_vane(cell, k, x, y, z, p.radius[i]));
    if (overlap > params.max_overlap * 2 * p.radius[i]) kept[i] = false;
  }
  pairs.for_each_overlap([&](std::size_t i, std::size_t j, double overlap, double) {
    if (kept[i] && kept[j] && overlap > params.max_overlap * 2 * std::min(p.radius[i], p.radius[j]))
      kept[p.radius[i] < p.radius[j] ? i : j] = false;
  });
  const analysis::ParticleTable fitted = p;
  p = keep(fitted, kept);
  analysis::ParticleTable started = keep(start, kept);
  result.dropped_unresolved = static_cast<std::size_t>(std::count(kept.begin(), kept.end(), false));

  // The overlap left after the last sweep, with the walls and between beads.
  result.max_overlap = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double x = p.x[i], y = p.y[i], z = p.z[i];
    const double r = std::hypot(x, y);
    double overlap = std::max({0.0, r + p.radius[i] - wall, face + p.radius[i] - z});
    for (int k = 0; k < cell.vane_count; ++k) overlap = std::max(overlap, out_of_vane(cell, k, x, y, z, p.radius[i]));
    result.max_overlap = std::max(result.max_overlap, overlap / (2 * p.radius[i]));
  }
  pairs.for_each_overlap([&](std::size_t i, std::size_t j, double overlap, double) {
    result.max_overlap = std::max(result.max_overlap, overlap / (2 * std::min(p.radius[i], p.radius[j])));
  });
  for (std::size_t i = 0; i < p.size(); ++i)
    result.max_shift = std::max(result.max_shift, std::hypot(p.x[i] - started.x[i], p.y[i] - started.y[i], p.z[i] - started.z[i]));
  result.particles = std::move(p);
  return result;
}

}  // namespace vmst::instrument::join
