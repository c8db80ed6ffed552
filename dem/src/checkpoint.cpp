#include "vmst/dem/checkpoint.h"

#include <stdexcept>

namespace vmst::dem {
namespace {

using History = contact::History;

h5::WriteOptions with_units(const std::string& units) {
  h5::WriteOptions options;
  options.units = units;
  return options;
}

void write_vectors(const h5::Object& g, const std::string& name, const std::vector<Eigen::Vector3d>& v,
                   const std::string& units) {
  std::vector<double> flat(3 * v.size());
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int a = 0; a < 3; ++a) flat[3 * k + a] = v[k][a];
  g.write<double>(name, flat, {v.size(), 3}, with_units(units));
}

std::vector<Eigen::Vector3d> read_vectors(const h5::Object& g, const std::string& name) {
  const auto flat = g.read<double>(name).data;
  std::vector<Eigen::Vector3d> v(flat.size() / 3);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = Eigen::Vector3d(flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]);
  return v;
}

void write_histories(const h5::Object& g, const std::vector<History>& h) {
  std::vector<Eigen::Vector3d> tangential(h.size()), rolling(h.size());
  std::vector<double> twisting(h.size()), age(h.size()), xi_max(h.size()), xi_plastic(h.size());
  std::vector<std::uint8_t> touching(h.size());
  for (std::size_t k = 0; k < h.size(); ++k) {
    tangential[k] = h[k].tangential_spring, rolling[k] = h[k].rolling_spring;
    twisting[k] = h[k].twisting_spring, age[k] = h[k].age, xi_max[k] = h[k].xi_max, xi_plastic[k] = h[k].xi_plastic;
    touching[k] = h[k].is_touching;
  }
  write_vectors(g, "tangential_spring", tangential, "m");
  write_vectors(g, "rolling_spring", rolling, "m");
  g.write(std::string("twisting_spring"), twisting, with_units("m"));
  g.write(std::string("age"), age, with_units("s"));
  g.write(std::string("xi_max"), xi_max, with_units("m"));
  g.write(std::string("xi_plastic"), xi_plastic, with_units("m"));
  g.write(std::string("is_touching"), touching);
}

std::vector<History> read_histories(const h5::Object& g) {
  const auto tangential = read_vectors(g, "tangential_spring"), rolling = read_vectors(g, "rolling_spring");
  const auto twisting = g.read<double>("twisting_spring").data, age = g.read<double>("age").data;
  const auto xi_max = g.read<double>("xi_max").data, xi_plastic = g.read<double>("xi_plastic").data;
  const auto touching = g.read<std::uint8_t>("is_touching").data;
  std::vector<History> h(touching.size());
  for (std::size_t k = 0; k < h.size(); ++k) {
    h[k].tangential_spring = tangential[k], h[k].rolling_spring = rolling[k];
    h[k].twisting_spring = twisting[k], h[k].age = age[k], h[k].xi_max = xi_max[k], h[k].xi_plastic = xi_plastic[k];
    h[k].is_touching = touching[k] != 0;
  }
  return h;
}

struct Column {
  const char* name;
  std::vector<double> ParticleState::*member;
  const char* units;
};
constexpr Column kColumns[] = {
    {"x", &ParticleState::x, "m"},          {"y", &ParticleState::y, "m"},
    {"z", &ParticleState::z, "m"},          {"vx", &ParticleState::vx, "m/s"},
    {"vy", &ParticleState::vy, "m/s"},      {"vz", &ParticleState::vz, "m/s"},
    {"wx", &ParticleState::wx, "rad/s"},    {"wy", &ParticleState::wy, "rad/s"},
    {"wz", &ParticleState::wz, "rad/s"},    {"fx", &ParticleState::fx, "N"},
    {"fy", &ParticleState::fy, "N"},        {"fz", &ParticleState::fz, "N"},
    {"tx", &ParticleState::tx, "N m"},      {"ty", &ParticleState::ty, "N m"},
    {"tz", &ParticleState::tz, "N m"},      {"radius", &ParticleState::radius, "m"},
    {"mass", &ParticleState::mass, "kg"},   {"inv_inertia", &ParticleState::inv_inertia, "1/(kg m^2)"},
    {"x_ref", &ParticleState::x_ref, "m"},  {"y_ref", &ParticleState::y_ref, "m"},
    {"z_ref", &ParticleState::z_ref, "m"},
};

}  // namespace

void write_checkpoint(const h5::Object& group, const State& state) {
  const ParticleState& p = state.particles;
  const h5::Object particles = group.create_group("particles");
  particles.write(std::string("id"), p.id);
  particles.write(std::string("material"), p.material);
  for (const Column& c : kColumns) particles.write(std::string(c.name), p.*c.member, with_units(c.units));

  const ContactList& list = state.contacts;
  const h5::Object contacts = group.create_group("contacts");
  contacts.write(std::string("offsets"), list.offsets);
  contacts.write(std::string("partner"), list.partner);
  contacts.write(std::string("image"), list.image);
  write_vectors(contacts, "force", list.force, "N");
  write_histories(contacts.create_group("history"), list.history);
  contacts.write(std::string("wall_particle"), list.wall_particle);
  contacts.write(std::string("wall_feature"), list.wall_feature);
  write_vectors(contacts, "wall_force", list.wall_force, "N");
  write_histories(contacts.create_group("wall_history"), list.wall_history);
  contacts.write_scalar<std::int64_t>("builds", list.builds);

  const h5::Object walls = group.create_group("walls");
  std::vector<Eigen::Vector3d> position, velocity, applied, force, torque, position_ref;
  std::vector<double> angle, angular_velocity, angle_ref;
  for (const WallState& w : state.walls) {
    position.push_back(w.position), velocity.push_back(w.velocity), applied.push_back(w.applied_force);
    force.push_back(w.force), torque.push_back(w.torque), position_ref.push_back(w.position_ref);
    angle.push_back(w.angle), angular_velocity.push_back(w.angular_velocity), angle_ref.push_back(w.angle_ref);
  }
  write_vectors(walls, "position", position, "m");
  write_vectors(walls, "velocity", velocity, "m/s");
  write_vectors(walls, "applied_force", applied, "N");
  write_vectors(walls, "force", force, "N");
  write_vectors(walls, "torque", torque, "N m");
  write_vectors(walls, "position_ref", position_ref, "m");
  walls.write(std::string("angle"), angle, with_units("rad"));
  walls.write(std::string("angular_velocity"), angular_velocity, with_units("rad/s"));
  walls.write(std::string("angle_ref"), angle_ref, with_units("rad"));

  const h5::Object le = group.create_group("lees_edwards");
  le.write_scalar<double>("offset", state.lees_edwards.offset, "m");
  le.write_scalar<double>("velocity", state.lees_edwards.velocity, "m/s");
  le.write_scalar<double>("offset_ref", state.lees_edwards.offset_ref, "m");

  group.write_scalar<double>("time", state.time, "s");
  group.write_scalar<std::int64_t>("step", state.step);
}

State read_checkpoint(const h5::Object& group) {
  State state;
  ParticleState& p = state.particles;
  const h5::Object particles = group.group("particles");
  p.id = particles.read<std::uint64_t>("id").data;
  p.material = particles.read<std::int32_t>("material").data;
  for (const Column& c : kColumns) {
    p.*c.member = particles.read<double>(c.name).data;
    if ((p.*c.member).size() != p.id.size())
      throw std::runtime_error(particles.file_name() + ":" + particles.path() + "/" + c.name +
                               ": length differs from id");
  }

  ContactList& list = state.contacts;
  const h5::Object contacts = group.group("contacts");
  list.offsets = contacts.read<std::uint32_t>("offsets").data;
  list.partner = contacts.read<std::uint32_t>("partner").data;
  list.image = contacts.read<std::uint8_t>("image").data;
  list.force = read_vectors(contacts, "force");
  list.history = read_histories(contacts.group("history"));
  list.wall_particle = contacts.read<std::uint32_t>("wall_particle").data;
  list.wall_feature = contacts.read<std::uint32_t>("wall_feature").data;
  list.wall_force = read_vectors(contacts, "wall_force");
  list.wall_history = read_histories(contacts.group("wall_history"));
  list.builds = contacts.read_scalar<std::int64_t>("builds");
  if (list.offsets.size() != p.size() + 1 || list.partner.size() != list.history.size() ||
      list.image.size() != list.history.size() || list.wall_particle.size() != list.wall_history.size())
    throw std::runtime_error(contacts.file_name() + ":" + contacts.path() + ": inconsistent contact list");

  const h5::Object walls = group.group("walls");
  const auto position = read_vectors(walls, "position"), velocity = read_vectors(walls, "velocity");
  const auto applied = read_vectors(walls, "applied_force"), force = read_vectors(walls, "force");
  const auto torque = read_vectors(walls, "torque"), position_ref = read_vectors(walls, "position_ref");
  const auto angle = walls.read<double>("angle").data, angular_velocity = walls.read<double>("angular_velocity").data;
  const auto angle_ref = walls.read<double>("angle_ref").data;
  state.walls.resize(angle.size());
  for (std::size_t b = 0; b < angle.size(); ++b) {
    WallState& w = state.walls[b];
    w.position = position[b], w.velocity = velocity[b], w.applied_force = applied[b], w.force = force[b];
    w.torque = torque[b], w.position_ref = position_ref[b], w.angle = angle[b];
    w.angular_velocity = angular_velocity[b], w.angle_ref = angle_ref[b];
  }
  if (group.exists("lees_edwards")) {  // checkpoints written before issue 8 have none
    const h5::Object le = group.group("lees_edwards");
    state.lees_edwards.offset = le.read_scalar<double>("offset");
    state.lees_edwards.velocity = le.read_scalar<double>("velocity");
    state.lees_edwards.offset_ref = le.read_scalar<double>("offset_ref");
  }
  state.time = group.read_scalar<double>("time");
  state.step = group.read_scalar<std::int64_t>("step");
  return state;
}

}  // namespace vmst::dem
