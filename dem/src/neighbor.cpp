// Cell grid + Verlet list with skin (O(N)), spatial reordering in cell order, and the
// carry-over of contact histories by stable ids across rebuilds and reordering.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "engine.h"
#include "vmst/dem/step.h"

namespace vmst::dem {
namespace {

struct Grid {
  std::array<int, 3> cells{1, 1, 1};
  Eigen::Vector3d lo, size;

  int coordinate(double x, int k) const {
    const int c = static_cast<int>(std::floor((x - lo[k]) / size[k]));
    return std::clamp(c, 0, cells[k] - 1);
  }
  std::uint32_t index(int cx, int cy, int cz) const {
    return static_cast<std::uint32_t>((cz * cells[1] + cy) * cells[0] + cx);
  }
};

Grid make_grid(const Model& model, const ParticleState& p) {
  Grid grid;
  const double r_max = p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
  const double cutoff = 2 * r_max + model.neighbor.skin;
  grid.lo = model.domain.lo;
  const Eigen::Vector3d length = model.domain.length();
  for (int k = 0; k < 3; ++k) {
    const bool is_flat = k == 2 && model.domain.dimension == 2;
    // Model::validate() asks 3 cutoffs of a periodic length, but a length can shrink in a run
    // (the caking cell's height control): two cells still list every pair at its one nearest
    // image; below two cutoffs a particle meets two images of a partner, which one list entry
    // per pair cannot hold.
    if (!is_flat && model.domain.is_periodic[k] && length[k] < 2 * cutoff) {
      char text[160];
      std::snprintf(text, sizeof text, "the periodic length %.4g in direction %d fell below twice the neighbour cutoff %.4g",
                    length[k], k, cutoff);
      throw std::runtime_error(text);
    }
    grid.cells[k] = is_flat ? 1 : std::max(1, static_cast<int>(std::floor(length[k] / cutoff)));
    // Bound the cell count so a huge empty box does not cost memory (cells are then larger).
    grid.cells[k] = std::min(grid.cells[k], 1 << 10);
    grid.size[k] = length[k] / grid.cells[k];
  }
  return grid;
}

}  // namespace

void place_walls(const Model& model, const State& state, Workspace& ws) {
  ws.placed.resize(model.features.size());
  for (std::size_t f = 0; f < model.features.size(); ++f)
    ws.placed[f] = place(model.features[f], state.walls[model.features[f].body]);
}

void build_contact_list(const Model& model, State& state, Workspace& ws) {
  ParticleState& p = state.particles;
  ContactList& list = state.contacts;
  const std::size_t n = p.size();
  const Domain& domain = model.domain;
  const Eigen::Vector3d length = domain.length();
  const double skin = model.neighbor.skin;

  // 1. Periodic positions back into the box (only here, so image codes stay valid between builds).
  wrap_into_box(model, state);
  const bool is_sheared = domain.is_lees_edwards;
  const double le_offset = state.lees_edwards.offset;

  // 2. The old list moves aside, with the ids its indices refer to: live histories are looked
  //    up in it by the pair's stable ids (owner = lower id, as stored), so each is copied once.
  std::swap(list.offsets, ws.old_offsets);
  std::swap(list.partner, ws.old_partner);
  std::swap(list.history, ws.old_history);
  std::swap(list.wall_particle, ws.old_wall_particle);
  std::swap(list.wall_feature, ws.old_wall_feature);
  std::swap(list.wall_history, ws.old_wall_history);
  ws.old_id = p.id;  // index_of_id below maps an id to its index in this (the old) order
  const std::uint64_t max_id = p.max_id();
  ws.index_of_id.assign(n ? max_id + 1 : 0, -1);
  for (std::size_t i = 0; i < n; ++i) ws.index_of_id[p.id[i]] = static_cast<std::int64_t>(i);
  auto old_owner = [&](std::uint64_t id) -> std::int64_t {
    const std::int64_t o = ws.index_of_id[id];
    return o >= 0 && static_cast<std::size_t>(o) + 1 < ws.old_offsets.size() ? o : -1;
  };
  auto old_history = [&](std::uint64_t owner, std::uint64_t partner) {
    const std::int64_t o = old_owner(owner);
    if (o >= 0)
      for (std::uint32_t k = ws.old_offsets[o]; k < ws.old_offsets[o + 1]; ++k)
        if (ws.old_history[k].is_touching && ws.old_id[ws.old_partner[k]] == partner) return ws.old_history[k];
    return contact::History{};
  };
  // Wall candidates were listed in particle order: the owner's entries are one sorted range.
  auto old_wall_history = [&](std::uint64_t owner, std::uint32_t feature) {
    const std::int64_t o = old_owner(owner);
    if (o >= 0) {
      const auto range = std::equal_range(ws.old_wall_particle.begin(), ws.old_wall_particle.end(), static_cast<std::uint32_t>(o));
      for (auto it = range.first; it != range.second; ++it) {
        const std::size_t k = static_cast<std::size_t>(it - ws.old_wall_particle.begin());
        if (ws.old_wall_history[k].is_touching && ws.old_wall_feature[k] == feature) return ws.old_wall_history[k];
      }
    }
    return contact::History{};
  };

  // 3. Bin; reorder the particles in cell order every reorder_every-th build.
  const Grid grid = make_grid(model, p);
  const std::size_t cell_count = static_cast<std::size_t>(grid.cells[0]) * grid.cells[1] * grid.cells[2];
  auto bin = [&] {
    ws.cell_of.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      ws.cell_of[i] = grid.index(grid.coordinate(p.x[i], 0), grid.coordinate(p.y[i], 1), grid.coordinate(p.z[i], 2));
    ws.cell_start.assign(cell_count + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++ws.cell_start[ws.cell_of[i] + 1];
    for (std::size_t c = 0; c < cell_count; ++c) ws.cell_start[c + 1] += ws.cell_start[c];
    ws.cell_items.resize(n);
    ws.order.assign(ws.cell_start.begin(), ws.cell_start.end() - 1);  // fill cursors
    for (std::size_t i = 0; i < n; ++i) ws.cell_items[ws.order[ws.cell_of[i]]++] = static_cast<std::uint32_t>(i);
  };
  bin();
  const int every = model.neighbor.reorder_every;
  if (every > 0 && list.builds % every == 0) {
    p.permute(ws.cell_items, ws.scratch_d, ws.scratch_id, ws.scratch_i);
    bin();  // now the identity within each cell
  }

  // 4. The half list by id over the 27 (2D: 9) neighbour cells, and the wall candidates within
  //    the skin. Each thread lists a contiguous range of owners: thread 0 into the list itself,
  //    the others into their own buffers, appended in thread order. The list is the same as
  //    one thread's, whatever the thread count.
  place_walls(model, state, ws);
  const int threads = ws.threads;
  ws.thread_lists.resize(static_cast<std::size_t>(threads));
  ws.thread_wall_start.assign(static_cast<std::size_t>(threads) + 1, 0);
  list.offsets.assign(n + 1, 0);
  p.x_ref.resize(n), p.y_ref.resize(n), p.z_ref.resize(n);
  const int reach_z = grid.cells[2] > 1 || domain.is_periodic[2] ? 1 : 0;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    Workspace::ThreadList& buffer = ws.thread_lists[static_cast<std::size_t>(t)];
    std::vector<std::uint32_t>& partner = t == 0 ? list.partner : buffer.partner;
    std::vector<std::uint8_t>& image = t == 0 ? list.image : buffer.image;
    std::vector<contact::History>& history = t == 0 ? list.history : buffer.history;
    std::vector<std::uint32_t>& wall_particle = t == 0 ? list.wall_particle : buffer.wall_particle;
    std::vector<std::uint32_t>& wall_feature = t == 0 ? list.wall_feature : buffer.wall_feature;
    std::vector<contact::History>& wall_history = t == 0 ? list.wall_history : buffer.wall_history;
    partner.clear(), image.clear(), history.clear();
    wall_particle.clear(), wall_feature.clear(), wall_history.clear();
    const std::size_t first = n * t / threads, last = n * (t + 1) / threads;
    for (std::size_t i = first; i < last; ++i) {
      const std::size_t listed = partner.size();
      const Eigen::Vector3d xi(p.x[i], p.y[i], p.z[i]);
      const int c[3] = {grid.coordinate(xi.x(), 0), grid.coordinate(xi.y(), 1), grid.coordinate(xi.z(), 2)};
      for (int oz = -reach_z; oz <= reach_z; ++oz)
        for (int oy = -1; oy <= 1; ++oy)
          for (int ox = -1; ox <= 1; ++ox) {
            const int o[3] = {ox, oy, oz};
            int cn[3], s[3];
            bool is_valid = true;
            for (int k = 0; k < 3; ++k) {
              cn[k] = c[k] + o[k];
              s[k] = 0;
              if (cn[k] < 0 || cn[k] >= grid.cells[k]) {
                if (!domain.is_periodic[k]) {
                  is_valid = false;
                  break;
                }
                s[k] = cn[k] < 0 ? -1 : 1;
                cn[k] -= s[k] * grid.cells[k];
              } else if (grid.cells[k] == 1 && o[k] != 0) {
                is_valid = false;  // a single cell in this direction: visited once, at o = 0
                break;
              }
            }
            if (!is_valid) continue;
            // Across a Lees-Edwards boundary the partner row is displaced by the offset: search
            // around x_i - sy offset, and take each partner at its nearest x image. With two
            // cells in x, ox = -1 and +1 are one cell: visited once.
            const bool is_across = is_sheared && s[1] != 0;
            if (is_across) {
              if (grid.cells[0] == 2 && ox == 1) continue;
              const double x_seen = xi.x() - s[1] * le_offset;
              const double wrapped = x_seen - length.x() * std::floor((x_seen - domain.lo.x()) / length.x());
              cn[0] = grid.coordinate(wrapped, 0) + ox;
              cn[0] = (cn[0] + grid.cells[0]) % grid.cells[0];
            }
            // With two cells in a periodic direction the other cell is visited at two images
            // (o = -1 and +1); the distance test keeps the nearer, the only one within reach.
            const std::uint32_t cell = grid.index(cn[0], cn[1], cn[2]);
            for (std::uint32_t q = ws.cell_start[cell]; q < ws.cell_start[cell + 1]; ++q) {
              const std::uint32_t j = ws.cell_items[q];
              if (p.id[j] <= p.id[i]) continue;
              if (is_across) s[0] = static_cast<int>(std::lround((xi.x() - p.x[j] - s[1] * le_offset) / length.x()));
              const Eigen::Vector3d shift(s[0] * length.x() + (is_sheared ? s[1] * le_offset : 0.0), s[1] * length.y(),
                                          s[2] * length.z());
              const Eigen::Vector3d d = xi - Eigen::Vector3d(p.x[j], p.y[j], p.z[j]) - shift;
              const double cut = p.radius[i] + p.radius[j] + skin;
              if (d.squaredNorm() >= cut * cut) continue;
              partner.push_back(j);
              image.push_back(static_cast<std::uint8_t>(image_code(s[0], s[1], s[2])));
              history.push_back(old_history(p.id[i], p.id[j]));
            }
          }
      list.offsets[i + 1] = static_cast<std::uint32_t>(partner.size() - listed);  // the count, summed below
      for (std::size_t f = 0; f < ws.placed.size(); ++f) {
        const WallGeometry g = wall_geometry(ws.placed[f], xi, domain.is_periodic, length);
        if (g.distance >= p.radius[i] + skin) continue;
        wall_particle.push_back(static_cast<std::uint32_t>(i));
        wall_feature.push_back(static_cast<std::uint32_t>(f));
        wall_history.push_back(old_wall_history(p.id[i], static_cast<std::uint32_t>(f)));
      }
    }
    ws.thread_wall_start[static_cast<std::size_t>(t) + 1] = wall_particle.size();
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t i = 0; i < n; ++i) list.offsets[i + 1] += list.offsets[i];
      for (int u = 0; u < threads; ++u) ws.thread_wall_start[u + 1] += ws.thread_wall_start[u];
      const std::size_t entries = list.offsets[n], walls = ws.thread_wall_start[threads];
      list.partner.resize(entries), list.image.resize(entries), list.history.resize(entries);
      list.wall_particle.resize(walls), list.wall_feature.resize(walls), list.wall_history.resize(walls);
      list.force.resize(entries), list.wall_force.resize(walls);
    }
    // 5. The buffers into place; zero forces; references for the displacement criterion.
    const std::size_t at = list.offsets[first], wall_at = ws.thread_wall_start[t];
    if (t > 0) {
      std::copy(buffer.partner.begin(), buffer.partner.end(), list.partner.begin() + at);
      std::copy(buffer.image.begin(), buffer.image.end(), list.image.begin() + at);
      std::copy(buffer.history.begin(), buffer.history.end(), list.history.begin() + at);
      std::copy(buffer.wall_particle.begin(), buffer.wall_particle.end(), list.wall_particle.begin() + wall_at);
      std::copy(buffer.wall_feature.begin(), buffer.wall_feature.end(), list.wall_feature.begin() + wall_at);
      std::copy(buffer.wall_history.begin(), buffer.wall_history.end(), list.wall_history.begin() + wall_at);
    }
    std::fill(list.force.begin() + at, list.force.begin() + list.offsets[last], Eigen::Vector3d::Zero());
    std::fill(list.wall_force.begin() + wall_at, list.wall_force.begin() + ws.thread_wall_start[t + 1],
              Eigen::Vector3d::Zero());
    for (std::size_t i = first; i < last; ++i) p.x_ref[i] = p.x[i], p.y_ref[i] = p.y[i], p.z_ref[i] = p.z[i];
  }

  for (auto& w : state.walls) w.position_ref = w.position, w.angle_ref = w.angle;
  update_images(model, state, ws);
  ++list.builds;
}

}  // namespace vmst::dem
