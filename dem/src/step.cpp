#include "vmst/dem/step.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "engine.h"

namespace vmst::dem {
namespace {

constexpr int kComponents = 6;  // fx fy fz tx ty tz

// The phases of a step, each run by every thread of a parallel region of step() (the
// worksharing loops inside are orphaned and bind to it); a step costs two joins and a barrier.

// Forces and torques of all contacts into this thread's buffers (zeroed first by the thread
// itself, so no barrier is needed before); wall loads into its wall buffer.
template <class Table>
void accumulate_forces(const Table& laws, const Model& model, State& state, Workspace& ws, double dt, int t) {
  ParticleState& p = state.particles;
  ContactList& list = state.contacts;
  const std::size_t n = p.size();
  const std::size_t bodies = model.bodies.size();
  const std::array<bool, 3> periodic = model.domain.is_periodic;
  const Eigen::Vector3d length = model.domain.length();

  double* const buffer = ws.force_buffer.data() + static_cast<std::size_t>(t) * kComponents * n;
  double *bfx = buffer, *bfy = buffer + n, *bfz = buffer + 2 * n;
  double *btx = buffer + 3 * n, *bty = buffer + 4 * n, *btz = buffer + 5 * n;
  for (int c = 0; c < kComponents; ++c)
    std::fill(buffer + c * n + ws.touched_begin[t], buffer + c * n + ws.touched_end[t], 0.0);
  double* const wall_load = ws.wall_buffer.data() + static_cast<std::size_t>(t) * kComponents * bodies;
  std::fill(wall_load, wall_load + kComponents * bodies, 0.0);
  double max_overlap = 0;
  std::int64_t worst_i = -1, worst_other = -1;

  // Pairs: this thread's owners (Workspace::owner_begin), so the order of every sum is fixed.
  for (std::size_t i = ws.owner_begin[t]; i < ws.owner_begin[t + 1]; ++i) {
    const Eigen::Vector3d xi(p.x[i], p.y[i], p.z[i]);
    const double ri = p.radius[i];
    const std::int32_t mi = p.material[i];
    Eigen::Vector3d f_i = Eigen::Vector3d::Zero(), t_i = Eigen::Vector3d::Zero();
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
      const std::uint32_t j = list.partner[k];
      const Eigen::Vector3d d = xi - Eigen::Vector3d(p.x[j], p.y[j], p.z[j]) - ws.image_shift[list.image[k]];
      const double r2 = d.squaredNorm(), cut = ri + p.radius[j];
      contact::History& h = list.history[k];
      if (r2 >= cut * cut && !h.is_touching) {
        list.force[k].setZero();
        continue;
      }
      const double dist = std::sqrt(r2);
      const contact::PairKinematics kin =
          pair_kinematics(p, static_cast<std::uint32_t>(i), j, d, dist, dt, ws.image_velocity[list.image[k]]);
      const contact::ContactForce c = contact::interact(laws.pair(mi, p.material[j]), kin, h);
      list.force[k] = c.force;
      f_i += c.force;
      t_i += c.torque_i;
      bfx[j] -= c.force.x(), bfy[j] -= c.force.y(), bfz[j] -= c.force.z();
      btx[j] += c.torque_j.x(), bty[j] += c.torque_j.y(), btz[j] += c.torque_j.z();
      const double fraction = kin.xi / (2 * std::min(ri, p.radius[j]));
      if (fraction > max_overlap) max_overlap = fraction, worst_i = static_cast<std::int64_t>(i), worst_other = p.id[j];
    }
    bfx[i] += f_i.x(), bfy[i] += f_i.y(), bfz[i] += f_i.z();
    btx[i] += t_i.x(), bty[i] += t_i.y(), btz[i] += t_i.z();
  }

  // Particle-wall contacts. The wall receives -F and the opposite of the particle's
  // angular-momentum change about the body origin, -((x_i - o) x F + tau_i).
  for (std::size_t k = ws.wall_begin[t]; k < ws.wall_begin[t + 1]; ++k) {
    const std::uint32_t i = list.wall_particle[k];
    const std::uint32_t f = list.wall_feature[k];
    const PlacedFeature& wall = ws.placed[f];
    const Eigen::Vector3d xi(p.x[i], p.y[i], p.z[i]);
    const WallGeometry g = wall_geometry(wall, xi, periodic, length);
    contact::History& h = list.wall_history[k];
    if (g.distance >= p.radius[i] && !h.is_touching) {
      list.wall_force[k].setZero();
      continue;
    }
    const contact::PairKinematics kin = wall_kinematics(p, i, g, wall, dt);
    const contact::ContactForce c = contact::interact_wall(laws.wall(p.material[i]), kin, h);
    list.wall_force[k] = c.force;
    bfx[i] += c.force.x(), bfy[i] += c.force.y(), bfz[i] += c.force.z();
    btx[i] += c.torque_i.x(), bty[i] += c.torque_i.y(), btz[i] += c.torque_i.z();
    const Eigen::Vector3d arm = xi - wall.origin;
    const Eigen::Vector3d torque = -(arm.cross(c.force) + c.torque_i);
    double* load = wall_load + kComponents * model.features[f].body;
    for (int a = 0; a < 3; ++a) load[a] -= c.force[a], load[3 + a] += torque[a];
    const double fraction = kin.xi / (2 * p.radius[i]);
    if (fraction > max_overlap) max_overlap = fraction, worst_i = i, worst_other = -static_cast<std::int64_t>(f) - 1;
  }
  ws.thread_overlap[t] = max_overlap;
  ws.thread_overlap_pair[2 * t] = worst_i;
  ws.thread_overlap_pair[2 * t + 1] = worst_other;
}

void visit_forces(const Model& model, State& state, Workspace& ws, int t) {
  // The law variant is visited once per step (per thread); the pair loop is compiled per law.
  std::visit([&](const auto& table) { accumulate_forces(table, model, state, ws, ws.time_step, t); }, model.laws);
}

// Sums the thread buffers in thread order with gravity into the particle arrays; with
// `half` > 0 also applies the second half kick and flags particles gone bad (lowest index
// per thread into ws.thread_first_bad).
void reduce_forces(const Model& model, State& state, Workspace& ws, double half, int t) {
  ParticleState& p = state.particles;
  const std::size_t n = p.size();
  const int threads = ws.threads;
  const Eigen::Vector3d gravity = model.integration.gravity;
  const bool is_flat = model.domain.dimension == 2;
  const Eigen::Vector3d lo = model.domain.lo, hi = model.domain.hi;
  const std::array<bool, 3> periodic = model.domain.is_periodic;
  const double max_r2 = model.failure.max_radius * model.failure.max_radius;
  std::size_t first_bad = n;
#pragma omp for schedule(static) nowait
  for (std::size_t i = 0; i < n; ++i) {
    double sum[kComponents] = {0, 0, 0, 0, 0, 0};
    for (int u = 0; u < threads; ++u) {
      if (i < ws.touched_begin[u] || i >= ws.touched_end[u]) continue;
      const double* b = ws.force_buffer.data() + static_cast<std::size_t>(u) * kComponents * n;
      for (int c = 0; c < kComponents; ++c) sum[c] += b[c * n + i];
    }
    p.fx[i] = sum[0] + p.mass[i] * gravity.x();
    p.fy[i] = sum[1] + p.mass[i] * gravity.y();
    p.fz[i] = sum[2] + p.mass[i] * gravity.z();
    p.tx[i] = sum[3], p.ty[i] = sum[4], p.tz[i] = sum[5];
    if (half == 0) continue;
    const double a = half / p.mass[i], b = half * p.inv_inertia[i];
    p.vx[i] += a * p.fx[i], p.vy[i] += a * p.fy[i], p.vz[i] += a * p.fz[i];
    p.wx[i] += b * p.tx[i], p.wy[i] += b * p.ty[i], p.wz[i] += b * p.tz[i];
    if (is_flat) p.vz[i] = 0, p.wx[i] = 0, p.wy[i] = 0;
    const double c[3] = {p.x[i], p.y[i], p.z[i]};
    bool is_bad = !std::isfinite(c[0] + c[1] + c[2] + p.vx[i] + p.vy[i] + p.vz[i] + p.wx[i] + p.wy[i] + p.wz[i]);
    for (int k = 0; k < 3; ++k)
      if (!periodic[k] && (c[k] < lo[k] || c[k] > hi[k])) is_bad = true;
    if (max_r2 > 0 && c[0] * c[0] + c[1] * c[1] > max_r2) is_bad = true;
    if (is_bad && i < first_bad) first_bad = i;
  }
  ws.thread_first_bad[t] = first_bad;
}

// Wall loads summed over the thread buffers in thread order (serial).
void reduce_wall_loads(const Model& model, State& state, const Workspace& ws) {
  const std::size_t bodies = model.bodies.size();
  for (std::size_t b = 0; b < bodies; ++b) {
    Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
    for (int u = 0; u < ws.threads; ++u) {
      const double* load = ws.wall_buffer.data() + (static_cast<std::size_t>(u) * bodies + b) * kComponents;
      for (int a = 0; a < 3; ++a) force[a] += load[a], torque[a] += load[3 + a];
    }
    state.walls[b].force = force;
    state.walls[b].torque = torque;
  }
}

void size_buffers(const State& state, Workspace& ws) {
  const std::size_t needed = static_cast<std::size_t>(ws.threads) * kComponents * state.particles.size();
  if (ws.force_buffer.size() != needed) ws.force_buffer.resize(needed);  // only when particles were added
}

// The partition of the force loop for the current list (see Workspace::owner_begin). Owners
// are split at equal shares of (list entries + owners): the pair loop's cost follows the
// entries, not the particle count, which varies through a bed under load.
void partition_work(const State& state, Workspace& ws) {
  const ContactList& list = state.contacts;
  const std::size_t n = state.particles.size(), walls = list.wall_particle.size();
  const auto threads = static_cast<std::size_t>(ws.threads);
  const bool has_list = list.offsets.size() == n + 1;
  const std::size_t total = (has_list ? list.size() : 0) + n;
  ws.owner_begin.assign(threads + 1, n);
  ws.wall_begin.assign(threads + 1, walls);
  ws.touched_begin.assign(threads, 0);
  ws.touched_end.assign(threads, 0);
  ws.owner_begin[0] = ws.wall_begin[0] = 0;
  std::size_t i = 0;
  for (std::size_t t = 1; t < threads; ++t) {
    while (i < n && (has_list ? list.offsets[i] : 0) + i < total * t / threads) ++i;
    ws.owner_begin[t] = i;
    ws.wall_begin[t] = walls * t / threads;
  }
  for (std::size_t t = 0; t < threads; ++t) {
    std::size_t lo = n, hi = 0;
    const std::size_t first = ws.owner_begin[t], last = ws.owner_begin[t + 1];
    if (first < last) lo = first, hi = last;
    if (has_list)
      for (std::uint32_t k = list.offsets[first]; k < list.offsets[last]; ++k)
        lo = std::min<std::size_t>(lo, list.partner[k]), hi = std::max<std::size_t>(hi, list.partner[k] + 1);
    for (std::size_t k = ws.wall_begin[t]; k < ws.wall_begin[t + 1]; ++k)
      lo = std::min<std::size_t>(lo, list.wall_particle[k]), hi = std::max<std::size_t>(hi, list.wall_particle[k] + 1);
    if (lo < hi) ws.touched_begin[t] = lo, ws.touched_end[t] = hi;
  }
  ws.partition_build = list.builds;
}

// The partition is made again when the list was rebuilt or replaced (a restart, a copy).
bool has_stale_partition(const State& state, const Workspace& ws) {
  const ContactList& list = state.contacts;
  return ws.partition_build != list.builds || ws.owner_begin.size() != static_cast<std::size_t>(ws.threads) + 1 ||
         ws.owner_begin.back() != state.particles.size() || ws.wall_begin.back() != list.wall_particle.size();
}

// Largest overlap of the last force evaluation, as a failure if beyond the limit.
Failure check_overlap(const Model& model, const State& state, const Workspace& ws, double& max_fraction) {
  Failure failure;
  int worst = 0;
  for (int t = 1; t < ws.threads; ++t)
    if (ws.thread_overlap[t] > ws.thread_overlap[worst]) worst = t;
  max_fraction = ws.thread_overlap[worst];
  if (max_fraction > model.failure.max_overlap_fraction) {
    failure.cause = Failure::Cause::overlap;
    failure.step = state.step;
    failure.particle = state.particles.id[ws.thread_overlap_pair[2 * worst]];
    failure.other = ws.thread_overlap_pair[2 * worst + 1];
    failure.value = max_fraction;
  }
  return failure;
}

}  // namespace

double shortest_collision_time(const Model& model, const ParticleState& particles) {
  if (particles.size() == 0) return 0;
  const double r_min = *std::min_element(particles.radius.begin(), particles.radius.end());
  const double m_min = *std::min_element(particles.mass.begin(), particles.mass.end());
  return contact::shortest_collision_time(model.laws, r_min, m_min, model.integration.collision_velocity);
}

namespace {

template <typename T>
std::size_t bytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

}  // namespace

std::size_t memory_bytes(const State& state) {
  const ParticleState& p = state.particles;
  std::size_t total = bytes(p.id) + bytes(p.material);
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx,
                        &p.ty, &p.tz, &p.radius, &p.mass, &p.inv_inertia, &p.x_ref, &p.y_ref, &p.z_ref})
    total += bytes(*v);
  const ContactList& c = state.contacts;
  total += bytes(c.offsets) + bytes(c.partner) + bytes(c.image) + bytes(c.history) + bytes(c.force);
  total += bytes(c.wall_particle) + bytes(c.wall_feature) + bytes(c.wall_history) + bytes(c.wall_force);
  return total + bytes(state.walls);
}

std::size_t memory_bytes(const Workspace& w) {
  std::size_t total = bytes(w.force_buffer) + bytes(w.wall_buffer) + bytes(w.thread_overlap) +
                      bytes(w.thread_overlap_pair) + bytes(w.placed) + bytes(w.image_shift) +
                      bytes(w.image_velocity);
  total += bytes(w.cell_of) + bytes(w.cell_start) + bytes(w.cell_items) + bytes(w.order) + bytes(w.index_of_id);
  total += bytes(w.old_id) + bytes(w.old_offsets) + bytes(w.old_partner) + bytes(w.old_history);
  total += bytes(w.old_wall_particle) + bytes(w.old_wall_feature) + bytes(w.old_wall_history);
  for (const auto& t : w.thread_lists)
    total += bytes(t.partner) + bytes(t.image) + bytes(t.history) + bytes(t.wall_particle) + bytes(t.wall_feature) +
             bytes(t.wall_history);
  total += bytes(w.thread_wall_start);
  total += bytes(w.scratch_d) + bytes(w.scratch_id) + bytes(w.scratch_i);
  total += bytes(w.owner_begin) + bytes(w.wall_begin) + bytes(w.touched_begin) + bytes(w.touched_end);
  return total + memory_bytes(w.last_good);
}

std::string Failure::message() const {
  char text[256];
  switch (cause) {
    case Cause::none:
      return "no failure";
    case Cause::not_finite:
      std::snprintf(text, sizeof text, "step %lld: particle %llu has a non-finite position or velocity",
                    static_cast<long long>(step), static_cast<unsigned long long>(particle));
      break;
    case Cause::overlap:
      if (other >= 0)
        std::snprintf(text, sizeof text, "step %lld: overlap of particles %llu and %lld is %.3g of a diameter",
                      static_cast<long long>(step), static_cast<unsigned long long>(particle),
                      static_cast<long long>(other), value);
      else
        std::snprintf(text, sizeof text, "step %lld: overlap of particle %llu with wall feature %lld is %.3g of a diameter",
                      static_cast<long long>(step), static_cast<unsigned long long>(particle),
                      static_cast<long long>(-other - 1), value);
      break;
    case Cause::left_cell:
      std::snprintf(text, sizeof text, "step %lld: particle %llu left the cell (coordinate %.6g m)",
                    static_cast<long long>(step), static_cast<unsigned long long>(particle), value);
      break;
  }
  return text;
}

Workspace::Workspace(const Model& model, const State& state, int thread_count) {
  const std::size_t n = state.particles.size();
  const int by_size = static_cast<int>((n + kParticlesPerThread - 1) / kParticlesPerThread);
  threads = thread_count > 0 ? thread_count : std::clamp(by_size, 1, std::max(1, omp_get_max_threads()));
  force_buffer.assign(static_cast<std::size_t>(threads) * kComponents * n, 0.0);
  wall_buffer.assign(static_cast<std::size_t>(threads) * kComponents * model.bodies.size(), 0.0);
  thread_overlap.assign(threads, 0.0);
  thread_overlap_pair.assign(2 * static_cast<std::size_t>(threads), -1);
  thread_travel.assign(threads, 0.0);
  thread_first_bad.assign(threads, 0);
  update_images(model, state, *this);
  collision_time = shortest_collision_time(model, state.particles);
  time_step = model.integration.time_step > 0 ? model.integration.time_step
                                              : model.integration.time_step_fraction * collision_time;
}

void refresh(const Model& model, State& state, Workspace& ws) {
  build_contact_list(model, state, ws);
  size_buffers(state, ws);
  partition_work(state, ws);
#pragma omp parallel num_threads(ws.threads)
  {
    const int t = omp_get_thread_num();
    visit_forces(model, state, ws, t);
#pragma omp barrier
    reduce_forces(model, state, ws, 0.0, t);
  }
  reduce_wall_loads(model, state, ws);
}

StepReport step(const Model& model, State& state, Workspace& ws) {
  StepReport report;
  ParticleState& p = state.particles;
  const std::size_t n = p.size();
  const double dt = ws.time_step, half = 0.5 * dt;
  const bool is_flat = model.domain.dimension == 2;
  size_buffers(state, ws);
  if (has_stale_partition(state, ws)) partition_work(state, ws);

  // Two parallel regions with the serial wall update between them: a list rebuild there runs
  // its own parallel regions (one nested in a `single` would run on one thread).
#pragma omp parallel num_threads(ws.threads)
  {
    const int t = omp_get_thread_num();
    // 1. Half kick and drift; the largest travel since the last list build.
    double travel2 = 0;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      const double a = half / p.mass[i], b = half * p.inv_inertia[i];
      p.vx[i] += a * p.fx[i], p.vy[i] += a * p.fy[i], p.vz[i] += a * p.fz[i];
      p.wx[i] += b * p.tx[i], p.wy[i] += b * p.ty[i], p.wz[i] += b * p.tz[i];
      if (is_flat) p.vz[i] = 0, p.wx[i] = 0, p.wy[i] = 0;
      p.x[i] += dt * p.vx[i], p.y[i] += dt * p.vy[i], p.z[i] += dt * p.vz[i];
      const double ex = p.x[i] - p.x_ref[i], ey = p.y[i] - p.y_ref[i], ez = p.z[i] - p.z_ref[i];
      travel2 = std::max(travel2, ex * ex + ey * ey + ez * ez);
    }
    ws.thread_travel[t] = travel2;
  }
  // Walls move; force-controlled axes get their half kick from the last load.
  double wall_travel = 0;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    WallState& w = state.walls[b];
    for (int a = 0; a < 3; ++a)
      if (model.bodies[b].is_force_controlled[a]) w.velocity[a] += half * (w.force[a] + w.applied_force[a]) / model.bodies[b].mass;
    w.position += dt * w.velocity;
    w.angle += dt * w.angular_velocity;
    wall_travel = std::max(wall_travel, (w.position - w.position_ref).norm() +
                                            std::abs(w.angle - w.angle_ref) * model.bodies[b].reach);
  }
  // The Lees-Edwards images move on; their drift since the build adds to a pair's travel.
  LeesEdwardsState& le = state.lees_edwards;
  if (model.domain.is_lees_edwards) le.offset += dt * le.velocity;
  const double image_drift = std::abs(le.offset - le.offset_ref);
  // 2. Rebuild when a pair may have closed the skin (each partner moving skin/2), or a
  //    particle and a wall together travelled the skin.
  const double travel = std::sqrt(*std::max_element(ws.thread_travel.begin(), ws.thread_travel.end()));
  const double skin = model.neighbor.skin;
  if (2 * travel + image_drift > skin || travel + wall_travel > skin) {
    build_contact_list(model, state, ws);
    partition_work(state, ws);
    report.rebuilt = true;
  } else {
    place_walls(model, state, ws);
  }
  update_images(model, state, ws);
#pragma omp parallel num_threads(ws.threads)
  {
    const int t = omp_get_thread_num();
    // 3. Forces; 4. their sum, the second half kick and the checks.
    visit_forces(model, state, ws, t);
#pragma omp barrier
    reduce_forces(model, state, ws, half, t);
  }
  reduce_wall_loads(model, state, ws);
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    WallState& w = state.walls[b];
    for (int a = 0; a < 3; ++a)
      if (model.bodies[b].is_force_controlled[a]) w.velocity[a] += half * (w.force[a] + w.applied_force[a]) / model.bodies[b].mass;
  }
  ++state.step;
  state.time += dt;

  report.failure = check_overlap(model, state, ws, report.max_overlap_fraction);
  const std::size_t first_bad = *std::min_element(ws.thread_first_bad.begin(), ws.thread_first_bad.end());
  if (first_bad < n) {
    const Eigen::Vector3d lo = model.domain.lo, hi = model.domain.hi;
    Failure& f = report.failure;
    f = Failure{};
    f.step = state.step;
    f.particle = p.id[first_bad];
    const double c[3] = {p.x[first_bad], p.y[first_bad], p.z[first_bad]};
    const bool is_finite = std::isfinite(c[0] + c[1] + c[2] + p.vx[first_bad] + p.vy[first_bad] + p.vz[first_bad] +
                                         p.wx[first_bad] + p.wy[first_bad] + p.wz[first_bad]);
    f.cause = is_finite ? Failure::Cause::left_cell : Failure::Cause::not_finite;
    f.value = std::numeric_limits<double>::quiet_NaN();
    if (is_finite)
      for (int k = 0; k < 3; ++k)
        if (!model.domain.is_periodic[k] && (c[k] < lo[k] || c[k] > hi[k])) f.value = c[k];
    if (is_finite && std::isnan(f.value)) f.value = std::hypot(c[0], c[1]);
  }
  return report;
}

RunReport run(const Model& model, State& state, Workspace& ws, std::int64_t steps,
              const std::function<void(const State&)>& after_step) {
  // The last good state is not copied every step (the whole state with its contact list, as
  // much memory traffic as a step itself): a snapshot is taken every kSnapshotEvery steps, and
  // on a failure the run goes back to it and replays up to the step before the failure. A
  // step is a function of the state and the thread count only (the determinism rule), so the
  // replay ends bitwise in the state the failing step started from.
  const bool is_kept = model.failure.keep_last_good;
  RunReport report;
  for (std::int64_t s = 0; s < steps; ++s) {
    if (is_kept && s % Workspace::kSnapshotEvery == 0) ws.last_good = state;
    const StepReport r = step(model, state, ws);
    report.rebuilds += r.rebuilt;
    report.max_overlap_fraction = std::max(report.max_overlap_fraction, r.max_overlap_fraction);
    if (r.failure.has_failed()) {
      report.failure = r.failure;
      if (is_kept) {
        std::swap(state, ws.last_good);
        while (state.step < r.failure.step - 1) step(model, state, ws);
      }
      return report;
    }
    ++report.steps_done;
    if (after_step) after_step(state);
  }
  return report;
}

}  // namespace vmst::dem
