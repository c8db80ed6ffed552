#include "vmst/instrument/join/dem_cell.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <unistd.h>

#include "vmst/core/h5.h"
#include "vmst/dem/checkpoint.h"
#include "vmst/dem/contact/registry.h"
#include "vmst/instrument/join/material_laws.h"

namespace vmst::instrument::join {
namespace {

double highest_stress(const Protocol& protocol) {
  if (protocol.envelope.highest_stress > 0) return protocol.envelope.highest_stress;
  double stress = protocol.limits.min_stress;
  std::vector<const Step*> stack;
  for (const Step& step : protocol.steps) stack.push_back(&step);
  while (!stack.empty()) {
    const Step* step = stack.back();
    stack.pop_back();
    if (const auto* load = std::get_if<SetLoad>(&step->action)) stress = std::max(stress, load->target);
    if (const auto* series = std::get_if<TorsionSeries>(&step->action))
      for (const Step& s : series->after_each) stack.push_back(&s);
    if (const auto* repeat = std::get_if<Repeat>(&step->action))
      for (const Step& s : repeat->steps) stack.push_back(&s);
  }
  return stress;
}

constexpr double kEarthGravity = 9.81;  // [m/s^2]

// A graded pour (the preparation density gradient effect): the beads low in the pour column,
// which land first and form the bottom of the bed, leave the sieve faster, by `extra` [m/s] at the
// lowest and linearly less up to none at the top. Harder impacts pack the bottom denser, as the
// real device's beds are (DESIGN.md section 4).
void grade_pour(dem::ParticleState& p, double extra) {
  if (p.size() == 0) return;
  const auto [low, high] = std::minmax_element(p.z.begin(), p.z.end());
  const double bottom = *low, span = std::max(*high - *low, 1e-300);
  for (std::size_t i = 0; i < p.size(); ++i) p.vz[i] -= extra * (1 - (p.z[i] - bottom) / span);
}

dem::TorsionCell make_cell(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params,
                           const analysis::ParticleTable* packing, DemCellFigures& figures,
                           dem::TorsionCellGeometry& geometry) {
  if (const auto problems = params.validate(); !problems.empty()) {
    std::string text = "DEM cell parameters:";
    for (const auto& p : problems) text += " " + p + ";";
    throw std::invalid_argument(text);
  }
  const Sample& sample = protocol.sample;
  figures.material = sample.material.kind;
  const double x50 = sample.size.median(), stress = highest_stress(protocol);
  // The sample's model from the protocol, then as its model effects change it (the one hook).
  const SampleModel model =
      EffectSet(protocol.effects).sample_model(nominal_sample_model(sample.material, x50, protocol.limits.min_stress));
  // The fill's raised gravity in proportion to the sample's (the ratio is exactly 1 when nominal).
  const double fill_gravity = params.fill_gravity * (model.gravity / kEarthGravity);
  MaterialLawsInput input;
  input.x50 = x50;
  input.highest_stress = stress;
  input.overlap_fraction = params.overlap_fraction;
  // The pour's impacts: leaving the sieve (a graded pour's lowest beads faster), then falling
  // twice the fill height under the fill's gravity as it is (the contacts' stiffness is bounded
  // by them, material_laws.h).
  input.impact_speed = params.pour_speed + model.pour_gradient + std::sqrt(4 * fill_gravity * scaled.fill_height);
  input.time_compression = params.time_compression;
  const MaterialLaws laws = material_laws(sample.material, model, input);
  figures.contact_law = laws.contact_law;
  figures.e_el = laws.e_el;
  figures.stiffness = laws.stiffness;
  figures.caking_time = laws.caking_time;
  figures.stiffness_ratio = figures.stiffness / (stress * x50);

  dem::TorsionCellParams cell;
  cell.geometry = cell_geometry(protocol, scaled);
  if (packing) {
    // The upper piston starts above the packing's top (as above a pour column).
    double top = 0;
    for (std::size_t i = 0; i < packing->size(); ++i) top = std::max(top, packing->z[i] + packing->radius[i]);
    cell.geometry.upper_z = std::max(cell.geometry.upper_z, top + cell.geometry.vane_height + sample.size.largest());
  }
  cell.sizes = dem_sizes(sample.size);
  cell.particle_count = packing ? packing->size() : static_cast<std::size_t>(std::llround(scaled.particles));
  cell.density = sample.material.density;
  cell.pour_speed = params.pour_speed;
  cell.seed = protocol.seed;
  geometry = cell.geometry;
  dem::TorsionCell made = dem::make_torsion_cell(cell, dem::contact::make_contact_model(laws.params));
  figures.gravity = model.gravity;
  made.model.integration.gravity = Eigen::Vector3d(0, 0, -fill_gravity);
  if (packing) {
    // The measured beads replace the pour column (make_torsion_cell sized the domain for as many).
    dem::ParticleState placed;
    for (std::size_t i = 0; i < packing->size(); ++i)
      placed.add_sphere(i, Eigen::Vector3d(packing->x[i], packing->y[i], packing->z[i]), packing->radius[i],
                        sample.material.density, 0);
    made.state.particles = std::move(placed);
    made.model.integration.gravity = Eigen::Vector3d(0, 0, -model.gravity);
  } else if (model.pour_gradient > 0) {
    grade_pour(made.state.particles, model.pour_gradient);
  }
  figures.particles = made.state.particles.size();
  return made;
}

}  // namespace

dem::TorsionCellGeometry cell_geometry(const Protocol& protocol, const ScaledExperiment& scaled) {
  const Sample& sample = protocol.sample;
  const double x50 = sample.size.median();
  dem::TorsionCellGeometry g;
  g.cylinder_radius = 0.5 * scaled.cell_diameter;
  // The chapter's 0.1 mm gap (~2.5 x90) and 60 um vanes scaled with the cell, but the vanes never
  // below one x50 and the gap never below two of the largest beads (the protocol's bound: x90, or
  // a sieve cut's top). Two beads whose diameters add up to more than the gap can lock across it
  // between a vane tip and the turning capillary (vane_nip_test): with a gap of one largest bead
  // the quick reference run faulted at 12.8 deg (20.3 with pointed tips); with two it runs to
  // 39.5 deg (session 10). In cells a few beads wide (the tests' tiny preset, the round trip's 600
  // beads) two beads of gap would leave vanes too short to grip the bed (0.43 of the radius: a
  // sparse bed fell two diameters past them), so where the vanes would not reach 2/3 of the radius
  // the gap is one largest bead (a narrower one jams). Nothing between buys freedom from columns:
  // most pairs of beads still span a gap of 1.2 largest.
  const double largest = sample.size.largest();
  const double least_gap = 2 * largest <= g.cylinder_radius / 3 ? 2 * largest : largest;
  g.gap = std::max(0.1e-3 * scaled.cell_scale, least_gap);
  g.vane_height = std::max(60e-6 * scaled.cell_scale, x50);
  g.vane_thickness = std::max(40e-6 * scaled.cell_scale, x50);
  g.upper_z = scaled.fill_height;
  // Flat tips: across the gap above no column locks at them, and with pointed tips the 4 g pour of
  // the effects test faults (5.01 % overlap, flat tips 4.2 %).
  g.pointed_vane_tips = false;
  return g;
}

dem::SizeDistribution dem_sizes(const SizeDistribution& size) {
  if (size.is_uniform) {
    dem::SizeDistribution d;
    d.kind = dem::SizeDistribution::Kind::uniform;
    d.d_min = size.min, d.d_max = size.max;
    return d;
  }
  return dem::SizeDistribution::from_x10_x50_x90(size.x10, size.x50, size.x90);
}

std::vector<std::string> DemCellParams::validate() const {
  std::vector<std::string> problems;
  if (!(overlap_fraction > 0 && overlap_fraction <= 1e-3))
    problems.push_back("overlap_fraction must be in (0, 1e-3] (DESIGN.md section 3)");
  if (!(fill_gravity > 0)) problems.push_back("fill_gravity must be positive");
  if (!(settled_kinetic_energy > 0)) problems.push_back("settled_kinetic_energy must be positive");
  if (max_fill_steps <= 0) problems.push_back("max_fill_steps must be positive");
  if (!(pour_speed >= 0)) problems.push_back("pour_speed must be >= 0");
  if (!(packing_relax_fall > 0)) problems.push_back("packing_relax_fall must be positive");
  if (!(approach_speed > 0)) problems.push_back("approach_speed must be positive");
  if (threads < 0) problems.push_back("threads must be >= 0");
  if (!(time_compression >= 1)) problems.push_back("time_compression must be >= 1");
  return problems;
}

DemCell::DemCell(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params)
    : cell_(make_cell(protocol, scaled, params, nullptr, figures_, geometry_)),
      workspace_(cell_.model, cell_.state, params.threads) {
  prepare(protocol, scaled, params, false);
}

DemCell::DemCell(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params,
                 const analysis::ParticleTable& packing)
    : cell_(make_cell(protocol, scaled, params, &packing, figures_, geometry_)),
      workspace_(cell_.model, cell_.state, params.threads) {
  prepare(protocol, scaled, params, true);
}

void DemCell::prepare(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params,
                      bool has_packing) {
  figures_.time_step = workspace_.time_step;
  dem::refresh(cell_.model, cell_.state, workspace_);
  const std::int64_t max_fill_steps = params.pour ? params.max_fill_steps : 1;
  // Sieving: the beads rain into the cell and settle under raised gravity (the fill is not
  // part of the protocol's time), then real gravity. A measured packing relaxes under real
  // gravity for the time a bead takes to fall packing_relax_fall x50 (what is left of its
  // geometric overlaps and any loose bead), then under the protocol's first load, which the
  // servo applies as after a pour.
  if (has_packing) {
    const double fall = std::sqrt(2 * params.packing_relax_fall * protocol.sample.size.median() / figures_.gravity);
    figures_.fill_steps = std::min<std::int64_t>(max_fill_steps, std::llround(fall / workspace_.time_step));
    run_steps(figures_.fill_steps);
  } else {
    const dem::RunReport fill = dem::settle(cell_.model, cell_.state, workspace_, max_fill_steps,
                                            params.settled_kinetic_energy, 200);
    if (fill.failure.has_failed()) throw std::runtime_error("DEM fill failed: " + fill.failure.message());
    if (params.pour && fill.steps_done >= max_fill_steps)
      throw std::runtime_error("DEM fill failed: the poured bed still moved after " + std::to_string(max_fill_steps) +
                               " DEM steps (max_fill_steps)");
    figures_.fill_steps = fill.steps_done;
    figures_.fill_overlap = fill.max_overlap_fraction;
  }
  cell_.model.integration.gravity = Eigen::Vector3d(0, 0, -figures_.gravity);
  const dem::ParticleState& p = cell_.state.particles;
  // The bed's height is twice the volume-weighted mean height of the bead centres (exact for a
  // uniform bed, and not set by one bead resting on the rough surface as the highest top is).
  double top = 0, volume = 0, moment = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    top = std::max(top, p.z[i] + p.radius[i]);
    const double v = std::pow(p.radius[i], 3);
    volume += v;
    moment += v * (p.z[i] - lower_face());
  }
  figures_.fill_height = 2 * moment / volume;
  figures_.lower_face = lower_face();
  figures_.vane_count = geometry_.vane_count;
  figures_.vane = dem::vane_outline(geometry_);
  if (params.pour && has_packing)
    std::fprintf(stderr, "vmst run: relaxed bed %.3f mm high after %lld DEM steps\n", figures_.fill_height * 1e3,
                 static_cast<long long>(figures_.fill_steps));
  else if (params.pour)
    std::fprintf(stderr, "vmst run: sieved bed %.3f mm high after %lld DEM steps (deepest overlap %.2g %% of a diameter)\n",
                 figures_.fill_height * 1e3, static_cast<long long>(figures_.fill_steps), 100 * figures_.fill_overlap);
  // The upper piston is put just above the bed (vane tips clear of it) and lowered until
  // it touches: the controller's load servo then starts from contact, not from far above.
  dem::WallState& upper = cell_.state.walls[cell_.bodies.upper_piston];
  upper.position.z() = std::min(upper.position.z(), top + geometry_.vane_height + 0.1 * protocol.sample.size.median());
  dem::refresh(cell_.model, cell_.state, workspace_);
  const double contact_force = 0.05 * protocol.limits.min_stress * M_PI * std::pow(0.5 * scaled.cell_diameter, 2);
  const auto chunk = std::max<std::int64_t>(1, std::llround(2e-6 / workspace_.time_step));
  upper.velocity.z() = -params.approach_speed;
  while (normal_force() < contact_force && piston_gap() > 0.2 * figures_.fill_height &&
         figures_.fill_steps < 4 * max_fill_steps) {
    run_steps(chunk);
    figures_.fill_steps += chunk;
  }
  upper.velocity.z() = 0;
}

double DemCell::lower_face() const { return cell_.state.walls[cell_.bodies.lower_piston].position.z(); }
double DemCell::upper_face() const { return cell_.state.walls[cell_.bodies.upper_piston].position.z(); }

double DemCell::normal_force() const { return cell_.state.walls[cell_.bodies.upper_piston].force.z(); }
double DemCell::torque() const { return cell_.state.walls[cell_.bodies.upper_piston].torque.z(); }
double DemCell::piston_gap() const { return upper_face() - lower_face(); }
double DemCell::upper_angle() const { return cell_.state.walls[cell_.bodies.upper_piston].angle; }
double DemCell::lower_angle() const { return cell_.state.walls[cell_.bodies.lower_piston].angle; }

void DemCell::set_piston_velocity(double velocity) {
  cell_.state.walls[cell_.bodies.upper_piston].velocity.z() = velocity;
}

void DemCell::set_angular_velocities(double upper, double lower, const RotationAxis& axis) {
  // The capillary turns with the upper piston (DESIGN.md section 3), both about `axis`: a body
  // turning at rate w about a vertical line through a, rather than about its own centre c, also
  // moves at w z x (c - a). The DEM's bodies turn about z only, so a tilted axis acts through
  // where it passes at each body's height (the capillary's at the bed's mid-height); the
  // capillary's own tilting, w sin(tilt) about a horizontal line, is left out.
  const double lean_x = std::tan(axis.tilt) * std::cos(axis.tilt_azimuth);
  const double lean_y = std::tan(axis.tilt) * std::sin(axis.tilt_azimuth);
  const auto turn_about_axis = [&](dem::WallState& body, double height) {
    const double ax = axis.offset_x + lean_x * (height - lower_face());
    const double ay = axis.offset_y + lean_y * (height - lower_face());
    body.angular_velocity = upper;
    body.velocity.x() = -upper * (body.position.y() - ay);
    body.velocity.y() = upper * (body.position.x() - ax);
  };
  turn_about_axis(cell_.state.walls[cell_.bodies.upper_piston], upper_face());
  turn_about_axis(cell_.state.walls[cell_.bodies.cylinder], 0.5 * (lower_face() + upper_face()));
  cell_.state.walls[cell_.bodies.lower_piston].angular_velocity = lower;
}

std::array<double, 2> DemCell::cylinder_centre() const {
  const dem::WallState& w = cell_.state.walls[cell_.bodies.cylinder];
  return {w.position.x(), w.position.y()};
}

std::array<double, 2> DemCell::upper_centre() const {
  const dem::WallState& w = cell_.state.walls[cell_.bodies.upper_piston];
  return {w.position.x(), w.position.y()};
}

void DemCell::run_steps(std::int64_t steps) {
  const dem::RunReport r = dem::run(cell_.model, cell_.state, workspace_, steps);
  if (r.failure.has_failed()) throw std::runtime_error("DEM: " + r.failure.message());
}

void DemCell::advance(double dt) {
  run_steps(std::max<std::int64_t>(1, std::llround(dt / workspace_.time_step)));
}

void DemCell::rest(double dt) {
  // Nothing moves; every contact that has formed grows older (caking).
  for (auto& h : cell_.state.contacts.history)
    if (h.is_touching) h.age += dt;
  for (auto& h : cell_.state.contacts.wall_history)
    if (h.is_touching) h.age += dt;
}

analysis::ParticleTable DemCell::particles() const {
  const dem::ParticleState& p = cell_.state.particles;
  analysis::ParticleTable t;
  for (std::size_t i = 0; i < p.size(); ++i) {
    t.id.push_back(static_cast<std::int64_t>(p.id[i]));
    t.x.push_back(p.x[i]), t.y.push_back(p.y[i]), t.z.push_back(p.z[i]);
    t.radius.push_back(p.radius[i]);
    t.material.push_back(p.material[i]);
  }
  return t;
}

namespace {

// dem's checkpoint is an HDF5 group; the run wants bytes, so it goes through a private
// temporary file.
std::string temporary_file() {
  std::string name = (std::filesystem::temp_directory_path() / "vmst-cell-XXXXXX").string();
  const int fd = mkstemp(name.data());
  if (fd < 0) throw std::runtime_error("cannot create a temporary file for the DEM checkpoint");
  close(fd);
  return name;
}

}  // namespace

std::vector<std::uint8_t> DemCell::save() const {
  const std::string name = temporary_file();
  {
    h5::File file(name, h5::Mode::create_truncate);
    dem::write_checkpoint(file.create_group("checkpoint"), cell_.state);
    file.write_scalar("gravity_z", cell_.model.integration.gravity.z(), "m/s^2");
  }
  std::ifstream in(name, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(name);
  return bytes;
}

void DemCell::restore(std::span<const std::uint8_t> bytes) {
  const std::string name = temporary_file();
  {
    std::ofstream out(name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  {
    h5::File file(name, h5::Mode::read_only);
    cell_.state = dem::read_checkpoint(file.group("checkpoint"));
    cell_.model.integration.gravity.z() = file.read_scalar<double>("gravity_z");
  }
  std::filesystem::remove(name);
  workspace_ = dem::Workspace(cell_.model, cell_.state, workspace_.threads);
}

}  // namespace vmst::instrument::join
