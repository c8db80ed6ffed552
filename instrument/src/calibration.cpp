#include "vmst/instrument/calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <variant>

#include "vmst/dem/cells.h"
#include "vmst/instrument/join/material_laws.h"

namespace vmst::instrument {

struct PlaneShearPacking {
  PlaneShearParams params;
  dem::PlaneShearCell cell;  // compacted at sigma
  double area = 0;           // of the walls [m^2]
  double t_0 = 0;            // x50 sqrt(rho/sigma) [s]
  double stress_speed = 0;   // sqrt(sigma/rho) [m/s]
  double stiffness = 0;      // k_n of the softened law [N/m]
  double compaction_seconds = 0;
};

namespace {

using Clock = std::chrono::steady_clock;

void throw_if_invalid(const std::string& what, const std::vector<std::string>& problems) {
  if (problems.empty()) return;
  std::string text = what + ":";
  for (const auto& p : problems) text += "\n  " + p;
  throw std::invalid_argument(text);
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The material's laws at sigma with sliding friction mu (and the twisting arm r_eff mu, as the
// chapter links them); adhesion normalised by the packing's <r_eff> = x50/4.
join::MaterialLaws laws_for(const PlaneShearParams& p, double mu) {
  Material material = p.material;
  material.friction = mu;
  join::MaterialLawsInput in;
  in.x50 = p.x50;
  in.highest_stress = p.normal_stress;
  in.overlap_fraction = p.overlap_fraction;
  in.impact_speed = 2 * p.closing_speed * std::sqrt(p.normal_stress / p.material.density);
  join::MaterialLaws laws = join::material_laws(material, join::nominal_sample_model(material, p.x50, p.cohesion_stress), in);
  std::visit([&](auto& law) { law.scales = {.mean_diameter = p.x50, .mean_r_eff = 0.25 * p.x50}; }, laws.params);
  return laws;
}

void check(const dem::RunReport& r, const char* phase) {
  if (r.failure.has_failed()) throw std::runtime_error(std::string("plane shear, ") + phase + ": " + r.failure.message());
}

// Load on the walls: sigma from the normal forces, tau from the shear forces, averaged over
// both walls (the particles push the upper wall up and drag it back along -x).
struct Load {
  double sigma = 0, tau = 0;
};
Load wall_load(const dem::PlaneShearCell& c, double area) {
  const dem::WallState& up = c.state.walls[c.bodies.upper];
  const dem::WallState& low = c.state.walls[c.bodies.lower];
  return {0.5 * (up.force.z() - low.force.z()) / area, 0.5 * (low.force.x() - up.force.x()) / area};
}

double gap(const dem::PlaneShearCell& c) {
  return c.state.walls[c.bodies.upper].position.z() - c.state.walls[c.bodies.lower].position.z();
}

// Shears for `count` blocks of `block_strain` at the upper wall's current velocity v (strain
// counted as v t / h); the block means of sigma and tau, and the solid fraction at each end.
struct Blocks {
  std::vector<double> strain, sigma, tau, solid_fraction;
  double max_overlap = 0;
  std::int64_t steps = 0;
};
Blocks shear_blocks(dem::PlaneShearCell& c, dem::Workspace& ws, double area, double shear_rate, std::size_t count,
                    double block_strain, double particle_volume) {
  Blocks b;
  const auto per_block = std::max<std::int64_t>(1, std::llround(block_strain / (shear_rate * ws.time_step)));
  double strain = 0;
  for (std::size_t k = 0; k < count; ++k) {
    Load sum;
    const dem::RunReport r = dem::run(c.model, c.state, ws, per_block, [&](const dem::State&) {
      const Load l = wall_load(c, area);
      sum.sigma += l.sigma, sum.tau += l.tau;
    });
    check(r, "shear");
    b.max_overlap = std::max(b.max_overlap, r.max_overlap_fraction);
    b.steps += r.steps_done;
    strain += static_cast<double>(per_block) * ws.time_step * shear_rate;
    b.strain.push_back(strain);
    b.sigma.push_back(sum.sigma / static_cast<double>(per_block));
    b.tau.push_back(sum.tau / static_cast<double>(per_block));
    b.solid_fraction.push_back(particle_volume / (area * gap(c)));
  }
  return b;
}

double particle_volume(const dem::ParticleState& p) {
  double v = 0;
  for (double r : p.radius) v += 4.0 / 3.0 * M_PI * r * r * r;
  return v;
}

}  // namespace

std::vector<std::string> PlaneShearParams::validate() const {
  std::vector<std::string> problems;
  for (const auto& p : sizes.validate()) problems.push_back("sizes: " + p);
  if (!(x50 > 0)) problems.push_back("x50 must be positive");
  if (!(material.density > 0)) problems.push_back("material.density must be positive");
  if (!(material.friction >= 0)) problems.push_back("material.friction must be >= 0");
  if (!(normal_stress > 0)) problems.push_back("normal_stress must be positive");
  if (!(cohesion_stress > 0)) problems.push_back("cohesion_stress must be positive");
  if (!(overlap_fraction > 0 && overlap_fraction <= 1e-3))
    problems.push_back("overlap_fraction must be in (0, 1e-3] (DESIGN.md section 3)");
  if (!(inertial_number > 0 && inertial_number <= 0.1)) problems.push_back("inertial_number must be in (0, 0.1]");
  if (!(length_x >= 3 && length_y >= 3)) problems.push_back("length_x and length_y must be >= 3 x50");
  if (vane_count < 1) problems.push_back("vane_count must be >= 1 (the walls drive the shear by their vanes)");
  if (!(vane_height > 0 && vane_thickness > 0)) problems.push_back("vane_height and vane_thickness must be positive");
  if (vane_count * vane_thickness >= length_x) problems.push_back("the vanes do not fit along x");
  if (particle_count < 20) problems.push_back("particle_count must be >= 20");
  if (!(closing_speed > 0 && closing_speed <= 1)) problems.push_back("closing_speed must be in (0, 1] sqrt(sigma/rho)");
  if (!(ramp_time > 0 && hold_time >= 0)) problems.push_back("ramp_time must be positive, hold_time >= 0");
  if (!(block_strain > 0 && strain >= 4 * block_strain)) problems.push_back("strain must hold at least 4 blocks of block_strain > 0");
  if (!(time_step_fraction > 0 && time_step_fraction <= 0.2)) problems.push_back("time_step_fraction must be in (0, 0.2]");
  if (threads < 0) problems.push_back("threads must be >= 0");
  return problems;
}

SteadyState steady_state(const std::vector<double>& x) {
  const std::size_t n = x.size();
  if (n < 4) throw std::invalid_argument("steady_state: at least 4 blocks needed, got " + std::to_string(n));
  SteadyState best;
  double best_mser = std::numeric_limits<double>::infinity();
  for (std::size_t d = 0; d <= n / 2; ++d) {
    const double m = n - d;
    const double mean = std::accumulate(x.begin() + static_cast<std::ptrdiff_t>(d), x.end(), 0.0) / m;
    double ss = 0;
    for (std::size_t i = d; i < n; ++i) ss += (x[i] - mean) * (x[i] - mean);
    if (const double mser = ss / (m * m); mser < best_mser) {
      best_mser = mser;
      best.warmup = d;
      best.mean = mean;
      best.standard_error = std::sqrt(ss / (m - 1) / m);
    }
  }
  return best;
}

PlaneShearBench::PlaneShearBench(const PlaneShearParams& params) : packing_(std::make_unique<PlaneShearPacking>()) {
  throw_if_invalid("plane shear", params.validate());
  const auto start = Clock::now();
  PlaneShearPacking& pk = *packing_;
  pk.params = params;
  const double x50 = params.x50, rho = params.material.density;
  pk.stress_speed = std::sqrt(params.normal_stress / rho);
  pk.t_0 = x50 / pk.stress_speed;

  // The cell: the lattice column of make_plane_shear_cell with the upper wall half a site above it.
  dem::PlaneShearCellParams cp;
  cp.sizes = params.sizes;
  cp.particle_count = params.particle_count;
  cp.density = rho;
  cp.seed = params.seed;
  cp.geometry.length_x = params.length_x * x50;
  cp.geometry.length_y = params.length_y * x50;
  cp.geometry.vane_count = params.vane_count;
  cp.geometry.vane_height = params.vane_height * x50;
  cp.geometry.vane_thickness = params.vane_thickness * x50;
  const std::vector<double> d = dem::sample_diameters(params.sizes, params.particle_count, params.seed);
  const double d_max = *std::max_element(d.begin(), d.end());
  const double a = cp.lattice_spacing * d_max;
  const auto per_layer = static_cast<std::size_t>(std::max(1.0, std::floor(cp.geometry.length_x / a)) *
                                                  std::max(1.0, std::floor(cp.geometry.length_y / a)));
  const double column_top = cp.geometry.vane_height + 0.6 * a +
                            static_cast<double>((params.particle_count - 1) / per_layer) * a + 0.5 * a;
  cp.geometry.upper_z = column_top + cp.geometry.vane_height + 0.5 * a;
  double mass = 0;
  for (double di : d) mass += rho * M_PI / 6 * di * di * di;
  cp.upper_wall_mass = mass;  // as heavy as the sample: slow enough to follow the packing
  const join::MaterialLaws laws = laws_for(params, params.material.friction);
  pk.stiffness = laws.stiffness;
  pk.cell = dem::make_plane_shear_cell(cp, dem::contact::make_contact_model(laws.params));
  dem::PlaneShearCell& c = pk.cell;
  c.model.integration.time_step_fraction = params.time_step_fraction;
  pk.area = cp.geometry.length_x * cp.geometry.length_y;

  // A gas: random velocities up to half the closing speed, so that the packing forgets the lattice.
  std::mt19937_64 generator(params.seed ^ 0x5deece66dULL);
  std::uniform_real_distribution<double> u(-1, 1);
  const double v_c = params.closing_speed * pk.stress_speed, v_gas = 0.5 * v_c;
  dem::ParticleState& p = c.state.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    p.vx[i] = v_gas * u(generator), p.vy[i] = v_gas * u(generator), p.vz[i] = v_gas * u(generator);

  // Closing: the upper wall moves down at v_c until it carries a fifth of the load (mean over
  // a chunk of steps, not a single impact of the gas).
  const double load = params.normal_stress * pk.area;
  dem::WallState& upper = c.state.walls[c.bodies.upper];
  dem::WallBody& upper_body = c.model.bodies[c.bodies.upper];
  upper_body.is_force_controlled = {false, false, false};
  upper.velocity.z() = -v_c;
  {
    dem::Workspace ws(c.model, c.state, params.threads);
    dem::refresh(c.model, c.state, ws);
    const auto chunk = std::max<std::int64_t>(10, std::llround(0.5 * pk.t_0 / ws.time_step));
    const auto max_steps = static_cast<std::int64_t>(2 * cp.geometry.upper_z / (v_c * ws.time_step));
    std::int64_t done = 0;
    for (;;) {
      double sum = 0;
      const dem::RunReport r = dem::run(c.model, c.state, ws, chunk, [&](const dem::State&) { sum += upper.force.z(); });
      check(r, "closing");
      done += r.steps_done;
      if (sum / static_cast<double>(chunk) >= 0.2 * load) break;
      if (done > max_steps) throw std::runtime_error("plane shear: the upper wall closed without meeting the packing");
    }
  }
  // Loading: force control along z, the load ramped from a fifth to sigma A, then held.
  upper_body.is_force_controlled = {false, false, true};
  upper_body.mass = mass;
  upper.velocity.z() = 0;
  {
    dem::Workspace ws(c.model, c.state, params.threads);
    dem::refresh(c.model, c.state, ws);
    const auto ramp = std::max<std::int64_t>(1, std::llround(params.ramp_time * pk.t_0 / ws.time_step));
    const auto hold = std::llround(params.hold_time * pk.t_0 / ws.time_step);
    const std::int64_t chunk = std::max<std::int64_t>(1, ramp / 100);
    for (std::int64_t s = 0; s < ramp + hold; s += chunk) {
      const double f = std::min(1.0, 0.2 + 0.8 * static_cast<double>(s + chunk) / static_cast<double>(ramp));
      upper.applied_force = Eigen::Vector3d(0, 0, -f * load);
      check(dem::run(c.model, c.state, ws, chunk), "loading");
    }
  }
  pk.compaction_seconds = seconds_since(start);
}

PlaneShearBench::~PlaneShearBench() = default;

const PlaneShearParams& PlaneShearBench::params() const { return packing_->params; }
double PlaneShearBench::compaction_seconds() const { return packing_->compaction_seconds; }

PlaneShearResult PlaneShearBench::shear(double mu) const {
  const auto start = Clock::now();
  const PlaneShearPacking& pk = *packing_;
  const PlaneShearParams& params = pk.params;
  dem::PlaneShearCell c = pk.cell;
  c.model.laws = dem::contact::make_contact_model(laws_for(params, mu).params);
  dem::Workspace ws(c.model, c.state, params.threads);
  dem::refresh(c.model, c.state, ws);

  PlaneShearResult out;
  out.gap = gap(c) - 2 * params.vane_height * params.x50;
  out.shear_rate = params.inertial_number * pk.stress_speed / params.x50;
  out.stiffness_ratio = pk.stiffness / (params.normal_stress * params.x50);
  c.state.walls[c.bodies.upper].velocity.x() = out.shear_rate * out.gap;
  const auto count = static_cast<std::size_t>(std::llround(params.strain / params.block_strain));
  const Blocks b = shear_blocks(c, ws, pk.area, out.shear_rate, count, params.block_strain,
                                particle_volume(c.state.particles));
  out.block_strain = b.strain;
  out.block_tau = b.tau;
  out.block_sigma = b.sigma;
  for (std::size_t k = 0; k < count; ++k) out.block_mu.push_back(b.tau[k] / b.sigma[k]);
  const SteadyState steady = steady_state(out.block_mu);
  out.warmup_blocks = steady.warmup;
  out.mu_macro = steady.mean;
  out.mu_uncertainty = steady.standard_error;
  const auto from = static_cast<std::ptrdiff_t>(steady.warmup);
  const double m = static_cast<double>(count - steady.warmup);
  out.tau = std::accumulate(b.tau.begin() + from, b.tau.end(), 0.0) / m;
  out.sigma = std::accumulate(b.sigma.begin() + from, b.sigma.end(), 0.0) / m;
  out.solid_fraction = std::accumulate(b.solid_fraction.begin() + from, b.solid_fraction.end(), 0.0) / m;
  out.inertial_number = out.shear_rate * params.x50 / std::sqrt(out.sigma / params.material.density);
  out.max_overlap_fraction = b.max_overlap;
  out.steps = b.steps;
  out.seconds = seconds_since(start);
  return out;
}

YieldTestResult PlaneShearBench::yield_test(const std::vector<double>& failure_fractions, double failure_strain,
                                            double window_strain, double relax_time) const {
  std::vector<std::string> problems;
  if (failure_fractions.size() < 2) problems.push_back("failure stresses: at least two");
  for (double f : failure_fractions)
    if (!(f > 0 && f < 1)) problems.push_back("failure stresses must be fractions in (0, 1) of the preshear stress");
  if (!(window_strain > 0 && failure_strain >= window_strain)) problems.push_back("need 0 < window_strain <= failure_strain");
  if (!(relax_time >= 0)) problems.push_back("relax_time must be >= 0");
  throw_if_invalid("plane shear yield test", problems);
  const PlaneShearPacking& pk = *packing_;
  const PlaneShearParams& params = pk.params;

  // Preshear to steady flow at sigma_pre; its point is the steady-state mean.
  dem::PlaneShearCell pre = pk.cell;
  dem::Workspace ws(pre.model, pre.state, params.threads);
  dem::refresh(pre.model, pre.state, ws);
  const double h = gap(pre) - 2 * params.vane_height * params.x50;
  const double rate = params.inertial_number * pk.stress_speed / params.x50, speed = rate * h;
  pre.state.walls[pre.bodies.upper].velocity.x() = speed;
  const double volume = particle_volume(pre.state.particles);
  const auto count = static_cast<std::size_t>(std::llround(params.strain / params.block_strain));
  const Blocks b = shear_blocks(pre, ws, pk.area, rate, count, params.block_strain, volume);
  std::vector<double> mu;
  for (std::size_t k = 0; k < count; ++k) mu.push_back(b.tau[k] / b.sigma[k]);
  const auto from = static_cast<std::ptrdiff_t>(steady_state(mu).warmup);
  const double m = static_cast<double>(count) - static_cast<double>(from);
  YieldTestResult result;
  result.preshear = {std::accumulate(b.sigma.begin() + from, b.sigma.end(), 0.0) / m,
                     std::accumulate(b.tau.begin() + from, b.tau.end(), 0.0) / m};

  // Each failure point from the preshear state: stop, unload to sigma_i, relax, shear again.
  const double load = params.normal_stress * pk.area;
  for (const double fraction : failure_fractions) {
    dem::PlaneShearCell run = pre;
    dem::Workspace rws(run.model, run.state, params.threads);
    dem::refresh(run.model, run.state, rws);
    dem::WallState& upper = run.state.walls[run.bodies.upper];
    upper.velocity.x() = 0;
    upper.applied_force = Eigen::Vector3d(0, 0, -fraction * load);
    check(dem::run(run.model, run.state, rws, std::llround(relax_time * pk.t_0 / rws.time_step)), "relaxing");
    upper.velocity.x() = speed;
    const auto windows = static_cast<std::size_t>(std::llround(failure_strain / window_strain));
    const Blocks w = shear_blocks(run, rws, pk.area, rate, windows, window_strain, volume);
    const auto peak = static_cast<std::size_t>(std::max_element(w.tau.begin(), w.tau.end()) - w.tau.begin());
    result.failure.push_back({w.sigma[peak], w.tau[peak]});
  }
  result.locus = analysis::yield_locus(result.preshear, result.failure);
  return result;
}

PlaneShearResult run_plane_shear(const PlaneShearParams& params) {
  const PlaneShearBench bench(params);
  PlaneShearResult r = bench.shear(params.material.friction);
  r.seconds += bench.compaction_seconds();
  return r;
}

std::vector<std::string> FrictionFitParams::validate() const {
  std::vector<std::string> problems;
  if (!(target > 0)) problems.push_back("target must be positive");
  if (!(target_uncertainty >= 0)) problems.push_back("target_uncertainty must be >= 0");
  if (!(mu_low >= 0 && mu_high > mu_low)) problems.push_back("the range needs 0 <= mu_low < mu_high");
  if (points < 3) problems.push_back("points must be >= 3 (a line and its scatter)");
  return problems;
}

FrictionFit fit_friction(const FrictionFitParams& params, const std::function<FrictionPoint(double mu)>& evaluate) {
  throw_if_invalid("friction fit", params.validate());
  FrictionFit out;
  for (int k = 0; k < params.points; ++k) {
    const double mu = params.mu_low + (params.mu_high - params.mu_low) * k / (params.points - 1);
    out.curve.push_back(evaluate(mu));
    if (!(out.curve.back().uncertainty > 0))
      throw std::invalid_argument("friction fit: the point at mu = " + std::to_string(mu) + " has no positive uncertainty");
  }
  // Weighted least squares about the weighted mean of mu (a, b uncorrelated there).
  double sw = 0, swx = 0, swy = 0;
  for (const FrictionPoint& p : out.curve) {
    const double w = 1 / (p.uncertainty * p.uncertainty);
    sw += w, swx += w * p.mu, swy += w * p.mu_macro;
  }
  const double x_mean = swx / sw, y_mean = swy / sw;
  double sxx = 0, sxy = 0;
  for (const FrictionPoint& p : out.curve) {
    const double w = 1 / (p.uncertainty * p.uncertainty);
    sxx += w * (p.mu - x_mean) * (p.mu - x_mean), sxy += w * (p.mu - x_mean) * (p.mu_macro - y_mean);
  }
  out.slope = sxy / sxx;
  out.intercept = y_mean - out.slope * x_mean;
  double chi2 = 0;
  for (const FrictionPoint& p : out.curve) {
    const double r = (p.mu_macro - out.intercept - out.slope * p.mu) / p.uncertainty;
    chi2 += r * r;
  }
  out.scatter_ratio = std::max(1.0, std::sqrt(chi2 / static_cast<double>(params.points - 2)));
  const double scale2 = out.scatter_ratio * out.scatter_ratio;
  const double var_b = scale2 / sxx, var_mean = scale2 / sw;
  out.slope_error = std::sqrt(var_b);
  out.covariance = -x_mean * var_b;  // a = y_mean - b x_mean
  out.intercept_error = std::sqrt(var_mean + x_mean * x_mean * var_b);
  out.is_increasing = out.slope > 2 * out.slope_error;
  if (!(out.slope > 0)) {
    out.mu = std::numeric_limits<double>::quiet_NaN();
    out.mu_uncertainty = std::numeric_limits<double>::infinity();
    return out;
  }
  // mu = (t - a) / b; by the delta method about the mean, where a and b decouple.
  out.mu = (params.target - out.intercept) / out.slope;
  const double dx = out.mu - x_mean;
  out.mu_uncertainty = std::sqrt(var_mean + dx * dx * var_b + params.target_uncertainty * params.target_uncertainty) / out.slope;
  out.is_bracketed = out.mu >= params.mu_low && out.mu <= params.mu_high;
  return out;
}

}  // namespace vmst::instrument
