#include "vmst/analysis/observables.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "vmst/analysis/density.h"
#include "vmst/analysis/kinematics.h"

namespace vmst::analysis {
namespace {

// Mean of the samples in each of `bins` equal time parts of the trace; an empty part takes the
// sample nearest its centre (a short move may hold fewer samples than bins).
std::vector<double> binned_means(const Trace& trace, int bins) {
  std::vector<double> mean(static_cast<std::size_t>(bins), 0.0);
  if (trace.time.empty()) return mean;
  const double t0 = trace.time.front(), t1 = trace.time.back();
  const double width = std::max(t1 - t0, 1e-300) / bins;
  std::vector<int> count(static_cast<std::size_t>(bins), 0);
  for (std::size_t i = 0; i < trace.time.size(); ++i) {
    const int b = std::clamp(static_cast<int>((trace.time[i] - t0) / width), 0, bins - 1);
    mean[static_cast<std::size_t>(b)] += trace.value[i];
    ++count[static_cast<std::size_t>(b)];
  }
  for (int b = 0; b < bins; ++b) {
    const auto k = static_cast<std::size_t>(b);
    if (count[k] > 0) {
      mean[k] /= count[k];
      continue;
    }
    const double centre = t0 + (b + 0.5) * width;
    std::size_t nearest = 0;
    for (std::size_t i = 1; i < trace.time.size(); ++i)
      if (std::abs(trace.time[i] - centre) < std::abs(trace.time[nearest] - centre)) nearest = i;
    mean[k] = trace.value[nearest];
  }
  return mean;
}

double change_over(const Trace& trace) {
  return trace.value.empty() ? 0.0 : trace.value.back() - trace.value.front();
}

double finite_or(double value, double fallback) {
  return std::isfinite(value) ? value : fallback;
}

// Slices of `volume` covering heights [z0, z1], clamped to the volume.
std::pair<std::size_t, std::size_t> slab(const Volume& volume, double z0, double z1) {
  const double last = static_cast<double>(volume.dims[2] - 1);
  const auto k = [&](double z) {
    return static_cast<std::size_t>(std::clamp(std::round((z - volume.origin[2]) / volume.voxel_size), 0.0, last));
  };
  return {k(z0), k(z1)};
}

// Mean grey value of the voxels of slices k0..k1 in `bins` rings of equal width over radii
// [from, to) about the axis, added as observable `name` at each ring's mid radius.
void add_ring_means(Observables& out, std::string_view name, int step, const Volume& t, std::size_t k0, std::size_t k1,
                    double from, double to, int bins) {
  std::vector<double> sum(static_cast<std::size_t>(bins), 0.0);
  std::vector<std::size_t> count(sum.size(), 0);
  for (std::size_t k = k0; k <= k1 && t.size() > 0; ++k)
    for (std::size_t j = 0; j < t.dims[1]; ++j)
      for (std::size_t i = 0; i < t.dims[0]; ++i) {
        const double r = std::hypot(t.position(0, double(i)), t.position(1, double(j)));
        if (r < from || r >= to) continue;
        const auto b = std::min(sum.size() - 1, static_cast<std::size_t>((r - from) / (to - from) * bins));
        sum[b] += t.at(i, j, k);
        ++count[b];
      }
  for (std::size_t b = 0; b < sum.size(); ++b)
    out.add(name, step, from + (double(b) + 0.5) / bins * (to - from), count[b] ? sum[b] / double(count[b]) : 0.0);
}

// The centre (x, y) of the outer edge of the capillary wall in slices k0..k1: in each of 32
// azimuth sectors, the grey values in rings a quarter voxel wide over radii [from, to), and the
// radius of a step from their peak to the air's 0 with the same area beyond the peak; the first
// azimuthal harmonic of those radii. (0, 0) where a sector holds no wall.
std::pair<double, double> wall_edge_centre(const Volume& t, std::size_t k0, std::size_t k1, double from, double to) {
  constexpr int kSectors = 32;
  const double ring = 0.25 * t.voxel_size;
  const int rings = std::max(2, static_cast<int>(std::ceil((to - from) / ring)));
  std::vector<double> sum(static_cast<std::size_t>(kSectors * rings), 0.0);
  std::vector<std::size_t> count(sum.size(), 0);
  for (std::size_t k = k0; k <= k1 && t.size() > 0; ++k)
    for (std::size_t j = 0; j < t.dims[1]; ++j)
      for (std::size_t i = 0; i < t.dims[0]; ++i) {
        const double px = t.position(0, double(i)), py = t.position(1, double(j));
        const double r = std::hypot(px, py);
        if (r < from || r >= to) continue;
        const double turn = std::atan2(py, px) / (2 * std::numbers::pi) + 0.5;  // [0, 1]
        const int a = std::min(kSectors - 1, static_cast<int>(turn * kSectors));
        const int b = std::min(rings - 1, static_cast<int>((r - from) / ring));
        sum[static_cast<std::size_t>(a * rings + b)] += t.at(i, j, k);
        ++count[static_cast<std::size_t>(a * rings + b)];
      }
  double x = 0, y = 0;
  for (int a = 0; a < kSectors; ++a) {
    std::vector<double> profile(static_cast<std::size_t>(rings), 0.0);
    for (int b = 0; b < rings; ++b) {
      const auto q = static_cast<std::size_t>(a * rings + b);
      profile[static_cast<std::size_t>(b)] = count[q] ? sum[q] / double(count[q]) : 0.0;
    }
    // The edge of a step from the peak's value to the air's (0) lies as far beyond the peak as the
    // profile's area beyond it over the peak: the partial rings of a sampled edge count in
    // proportion, so the radius is not quantised to the rings.
    const auto peak = std::max_element(profile.begin(), profile.end());
    if (!(*peak > 0)) return {0.0, 0.0};
    double beyond = 0;
    for (auto q = peak + 1; q != profile.end(); ++q) beyond += *q / *peak;
    const double edge = from + (double(peak - profile.begin()) + 0.5 + beyond) * ring;
    const double phi = ((a + 0.5) / kSectors - 0.5) * 2 * std::numbers::pi;
    x += 2.0 / kSectors * edge * std::cos(phi);
    y += 2.0 / kSectors * edge * std::sin(phi);
  }
  return {x, y};
}

// Rotation about the nominal axis of the lowest (top = false) or highest tenth of the linked
// particles of `a` on their way to b (at least five): least squares of the tangential
// displacements r dphi = r omega, omega = sum r^2 dphi / sum r^2 (each centre is found to the
// same precision in x and y). A tenth by rank, not a height band: a few segmentation artefacts
// at a piston face then cannot make up the layer.
double layer_rotation(const ParticleTable& a, const ParticleTable& b, const Links& links, bool top) {
  std::vector<std::pair<double, std::size_t>> linked;
  for (std::size_t i = 0; i < a.size() && i < links.target.size(); ++i)
    if (links.target[i] >= 0) linked.push_back({a.z[i], i});
  if (linked.empty()) return 0.0;
  std::sort(linked.begin(), linked.end());
  if (top) std::reverse(linked.begin(), linked.end());
  const std::size_t count = std::min(linked.size(), std::max<std::size_t>(5, linked.size() / 10));
  double moment = 0, inertia = 0;
  for (std::size_t n = 0; n < count; ++n) {
    const std::size_t i = linked[n].second, k = static_cast<std::size_t>(links.target[i]);
    const double r2 = a.x[i] * a.x[i] + a.y[i] * a.y[i];
    const double cross = a.x[i] * b.y[k] - a.y[i] * b.x[k];
    const double dot = a.x[i] * b.x[k] + a.y[i] * b.y[k];
    moment += r2 * std::atan2(cross, dot);
    inertia += r2;
  }
  return inertia > 0 ? moment / inertia : 0.0;
}

}  // namespace

std::vector<std::string> ObservableParams::validate() const {
  std::vector<std::string> problems;
  if (!(cell_radius > 0)) problems.push_back("cell_radius must be positive");
  if (!(particle_diameter > 0)) problems.push_back("particle_diameter must be positive");
  if (!(z_high > z_low)) problems.push_back("z_high must lie above z_low");
  if (angle_bins < 1) problems.push_back("angle_bins must be at least 1");
  if (band_bins < 1) problems.push_back("band_bins must be at least 1");
  if (density_r < 1 || density_z < 1) problems.push_back("density_r and density_z must be at least 1");
  if (grey_bins < 1) problems.push_back("grey_bins must be at least 1");
  if (!(grey_extent > 0)) problems.push_back("grey_extent must be positive");
  if (wall_bins < 1) problems.push_back("wall_bins must be at least 1");
  if (!(wall_to > wall_from && wall_from >= 0)) problems.push_back("wall_to must lie above wall_from >= 0");
  if (!(noise_to > noise_from && noise_from >= 0)) problems.push_back("noise_to must lie above noise_from >= 0");
  return problems;
}

Observables compute_observables(const SessionView& view, const ObservableParams& p) {
  if (const auto problems = p.validate(); !problems.empty())
    throw std::invalid_argument("compute_observables: " + problems.front());
  Observables out;
  const double d = p.particle_diameter, height = p.z_high - p.z_low, z_mid = 0.5 * (p.z_low + p.z_high);

  // Sensor logs over the shear angle.
  for (const ShearLog& move : view.shears) {
    const std::vector<double> torque = binned_means(move.torque, p.angle_bins);
    const std::vector<double> axial = binned_means(move.axial_position, p.angle_bins);
    for (int b = 0; b < p.angle_bins; ++b) {
      const double angle = move.from + (b + 0.5) / p.angle_bins * (move.to - move.from);
      out.add("torque", move.step, angle, torque[static_cast<std::size_t>(b)]);
      out.add("axial_position", move.step, angle, axial[static_cast<std::size_t>(b)]);
    }
  }

  for (std::size_t s = 0; s < view.scans.size(); ++s) {
    const ScanView& scan = view.scans[s];
    if (scan.has_links && s > 0) {
      const ScanView& previous = view.scans[s - 1];
      const double step_angle = scan.angle - previous.angle;
      // The shear band per radial bin (eq. 13) about the axis the displacements imply.
      const StepPairs pair{&previous.particles, &scan.particles, &scan.links};
      AxisFit axis = fit_axis(std::span(&pair, 1), 2 * d, 0.05 * d);
      if (!std::isfinite(axis.x0) || !std::isfinite(axis.y0) || !std::isfinite(axis.tx) || !std::isfinite(axis.ty))
        axis = AxisFit{};
      const AngularDisplacement v =
          normalized_angular_displacement(previous.particles, scan.particles, scan.links, axis, 0, step_angle);
      for (int b = 0; b < p.band_bins; ++b) {
        // Equal-area bins: each holds about as many particles.
        const double r0 = p.cell_radius * std::sqrt(double(b) / p.band_bins);
        const double r1 = p.cell_radius * std::sqrt(double(b + 1) / p.band_bins);
        std::vector<double> z, value;
        for (std::size_t i = 0; i < v.r.size(); ++i)
          if (v.r[i] >= r0 && v.r[i] < r1 && v.z[i] >= p.z_low && v.z[i] <= p.z_high && std::isfinite(v.v[i]))
            z.push_back(v.z[i]), value.push_back(v.v[i]);
        // Unweighted, unlike the pooled fit: an observable need only be the same statistic in model
        // and measurement. Weighted by (r x step)^2, these per-step fits of a few dozen beads made
        // the diagnosis worse on the tiny cell (the nulls' chi^2 threshold 5.1 -> 12.3, a band_width
        // misfit of 119 per observable, two of five centre-of-rotation sessions unexplained).
        ErfFit fit;
        if (z.size() >= 8) fit = fit_erf(z, value);
        const bool usable = fit.converged && std::isfinite(fit.z_sb) && std::isfinite(fit.w_sb);
        const double z_sb = usable ? std::clamp(fit.z_sb, p.z_low, p.z_high) : z_mid;
        const double w_sb = usable ? std::clamp(std::abs(fit.w_sb), 0.1 * d, height) : 0.25 * height;
        const double r = 0.5 * (r0 + r1);
        out.add("band_height", scan.step, r, z_sb);
        out.add("band_width", scan.step, r, w_sb);
      }
      // The first azimuthal harmonic of the displacements, as the axis it implies.
      out.add("axis_harmonic", scan.step, 0, finite_or(axis.x0 + axis.tx * z_mid, 0));
      out.add("axis_harmonic", scan.step, 1, finite_or(axis.y0 + axis.ty * z_mid, 0));
      out.add("axis_harmonic", scan.step, 2, finite_or(axis.tx * height, 0));
      out.add("axis_harmonic", scan.step, 3, finite_or(axis.ty * height, 0));

      // Piston rotations: of the lowest and the highest layer of particles tracked in the
      // images (eq. 1's correlation on a slab of one layer cannot see a tenth of a voxel at
      // the tiny preset's resolution; thirty tracked centres can), and of both pistons' angle
      // sensors over the moves since the last scan.
      double sensor_lower = 0, sensor_upper = 0;
      for (int m = previous.shear_before + 1; m <= scan.shear_before; ++m) {
        if (m < 0 || m >= static_cast<int>(view.shears.size())) continue;
        sensor_lower += change_over(view.shears[static_cast<std::size_t>(m)].lower_angle);
        sensor_upper += change_over(view.shears[static_cast<std::size_t>(m)].upper_angle);
      }
      out.add("piston_rotation", scan.step, 0, layer_rotation(previous.particles, scan.particles, scan.links, false));
      out.add("piston_rotation", scan.step, 1, layer_rotation(previous.particles, scan.particles, scan.links, true));
      // The lower sensor per commanded rotation as the upper sensor measured it: both are
      // sampled at the same instants, so where the samples fall in a move cancels out.
      out.add("piston_rotation", scan.step, 2,
              sensor_upper != 0 ? sensor_lower * (scan.angle - previous.angle) / sensor_upper : sensor_lower);
      out.add("piston_rotation", scan.step, 3, sensor_upper);
    }

    // Packing fraction n(r, z) on a coarse grid.
    DensityParams density;
    for (int i = 0; i < p.density_r; ++i) density.r.push_back((i + 0.5) / p.density_r * p.cell_radius);
    for (int k = 0; k < p.density_z; ++k) density.z.push_back(p.z_low + (k + 0.5) / p.density_z * height);
    const DensityField field = coarse_grain(scan.particles, density);
    for (int k = 0; k < p.density_z; ++k)
      for (int i = 0; i < p.density_r; ++i)
        out.add("density", scan.step, density.z[static_cast<std::size_t>(k)],
                field.packing[static_cast<std::size_t>(k * p.density_r + i)]);

    // Grey values in rings over the middle half of the bed, out past the capillary wall.
    const Volume& t = scan.tomogram;
    const double extent = p.grey_extent * p.cell_radius;
    const auto [k0, k1] = slab(t, p.z_low + 0.25 * height, p.z_high - 0.25 * height);
    add_ring_means(out, "grey_profile", scan.step, t, k0, k1, 0, extent, p.grey_bins);

    // Where the capillary is in the tomogram: the centre of its wall's outer edge (air beyond it,
    // no bead), from the edge's radius r(phi) in azimuth sectors, r = r0 + x cos phi + y sin phi.
    // A blur or a misplaced centre of rotation moves the edge alike at every azimuth and leaves
    // the centre; a capillary off the reconstruction's axis moves it, linearly (a weighted centre
    // of a ring starting at the wall's inner radius amplified a shift five times and unevenly:
    // the wall crossing the ring's inner boundary on one side lost weight there).
    const auto [x, y] = wall_edge_centre(t, k0, k1, p.cell_radius, extent);
    out.add("capillary_centre", scan.step, 0, x);
    out.add("capillary_centre", scan.step, 1, y);

    // The capillary wall's profile at a quarter of a voxel and better (the rings average many
    // voxel centres at every distance from the axis): a wall thinner than the imaging's point
    // spread (the scaled presets': 5.6 um at the tiny one) shows its line spread. A blur widens it as a Gaussian does; a centre-of-rotation
    // offset of a 360 deg scan splits it into two edges at +- the offset (the transfer function
    // cos(2 pi k offset)). To leading order in either both widen it alike, so the profile alone
    // barely tells them apart (at the tiny preset, a 5 um blur's and a 3 um offset's signatures
    // on it overlap 0.91).
    add_ring_means(out, "wall_profile", scan.step, t, k0, k1, p.wall_from * p.cell_radius, p.wall_to * p.cell_radius,
                   p.wall_bins);

    // The tomogram's noise where nothing varies along the axis (the air ring outside the
    // capillary): sqrt(<(v(k+1) - v(k))^2> / 2) between vertical neighbours, which the wall and
    // the ring's radial profile leave out. A detector blur acts after the quanta are counted and
    // smooths their noise too; a centre-of-rotation offset moves the projections and leaves their
    // noise as it was: this separates the two, which the profiles alone barely do.
    const double noise_from = p.noise_from * p.cell_radius, noise_to = p.noise_to * p.cell_radius;
    double square = 0;
    std::size_t pairs = 0;
    for (std::size_t k = 0; k + 1 < t.dims[2] && t.size() > 0; ++k)
      for (std::size_t j = 0; j < t.dims[1]; ++j)
        for (std::size_t i = 0; i < t.dims[0]; ++i) {
          const double r = std::hypot(t.position(0, double(i)), t.position(1, double(j)));
          if (r < noise_from || r >= noise_to) continue;
          const double step = double(t.at(i, j, k + 1)) - double(t.at(i, j, k));
          square += step * step, ++pairs;
        }
    out.add("grey_noise", scan.step, 0, pairs ? std::sqrt(0.5 * square / double(pairs)) : 0.0);
  }
  return out;
}

}  // namespace vmst::analysis
