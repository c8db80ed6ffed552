// Cell grid + Verlet list with skin (O(N)), spatial reordering in cell order, and the
// carry-over of contact histories by stable ids across rebuilds and reordering.
#include <algorithm>
#include <cmath>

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

  // 2. Collect the live histories by stable ids (owner = lower id, as stored).
  ws.carried.clear();
  for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k)
      if (list.history[k].is_touching) ws.carried.push_back({p.id[i], p.id[list.partner[k]], list.history[k]});
  ws.carried_walls.clear();
  for (std::size_t k = 0; k < list.wall_particle.size(); ++k)
    if (list.wall_history[k].is_touching)
      ws.carried_walls.push_back({p.id[list.wall_particle[k]], list.wall_feature[k], list.wall_history[k]});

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

  // 4. Stable id -> index, and the carried histories grouped by their owner's new index.
  const std::uint64_t max_id = p.max_id();
  ws.index_of_id.assign(n ? max_id + 1 : 0, -1);
  for (std::size_t i = 0; i < n; ++i) ws.index_of_id[p.id[i]] = static_cast<std::int64_t>(i);
  // Sorted in place by the owner's new index (records of particles gone are dropped), so the
  // histories are held once; then CSR offsets per owner.
  auto group = [&](std::vector<Workspace::CarriedContact>& records, std::vector<std::uint32_t>& start) {
    auto is_gone = [&](const Workspace::CarriedContact& r) { return r.owner > max_id || ws.index_of_id[r.owner] < 0; };
    records.erase(std::remove_if(records.begin(), records.end(), is_gone), records.end());
    for (auto& r : records) r.owner = static_cast<std::uint64_t>(ws.index_of_id[r.owner]);
    std::sort(records.begin(), records.end(), [](const auto& a, const auto& b) {
      return a.owner != b.owner ? a.owner < b.owner : a.partner < b.partner;
    });
    start.assign(n + 1, 0);
    for (const auto& r : records) ++start[r.owner + 1];
    for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  };
  group(ws.carried, ws.carried_start);
  group(ws.carried_walls, ws.carried_wall_start);
  auto carried_history = [](const std::vector<std::uint32_t>& start, const std::vector<Workspace::CarriedContact>& sorted,
                            std::size_t owner, std::uint64_t partner) {
    for (std::uint32_t k = start[owner]; k < start[owner + 1]; ++k)
      if (sorted[k].partner == partner) return sorted[k].history;
    return contact::History{};
  };

  // 5. The half list by id over the 27 (2D: 9) neighbour cells.
  list.offsets.assign(n + 1, 0);
  list.partner.clear();
  list.image.clear();
  list.history.clear();
  const int reach_z = grid.cells[2] > 1 || domain.is_periodic[2] ? 1 : 0;
  for (std::size_t i = 0; i < n; ++i) {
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
              if (!domain.is_periodic[k] || grid.cells[k] < 3) {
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
          // around x_i - sy offset, and take each partner at its nearest x image.
          const bool is_across = is_sheared && s[1] != 0;
          if (is_across) {
            const double x_seen = xi.x() - s[1] * le_offset;
            const double wrapped = x_seen - length.x() * std::floor((x_seen - domain.lo.x()) / length.x());
            cn[0] = grid.coordinate(wrapped, 0) + ox;
            cn[0] = (cn[0] + grid.cells[0]) % grid.cells[0];
          }
          // A periodic direction with fewer than 3 cells is handled as images of one row:
          // Model::validate() rejects it, so s stays within {-1, 0, 1}.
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
            list.partner.push_back(j);
            list.image.push_back(static_cast<std::uint8_t>(image_code(s[0], s[1], s[2])));
            list.history.push_back(carried_history(ws.carried_start, ws.carried, i, p.id[j]));
          }
        }
    list.offsets[i + 1] = static_cast<std::uint32_t>(list.partner.size());
  }

  // 6. Wall candidates within the skin, for the walls where they are now.
  place_walls(model, state, ws);
  list.wall_particle.clear();
  list.wall_feature.clear();
  list.wall_history.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d xi(p.x[i], p.y[i], p.z[i]);
    for (std::size_t f = 0; f < ws.placed.size(); ++f) {
      const WallGeometry g = wall_geometry(ws.placed[f], xi, domain.is_periodic, length);
      if (g.distance >= p.radius[i] + skin) continue;
      list.wall_particle.push_back(static_cast<std::uint32_t>(i));
      list.wall_feature.push_back(static_cast<std::uint32_t>(f));
      list.wall_history.push_back(carried_history(ws.carried_wall_start, ws.carried_walls, i, f));
    }
  }

  list.force.assign(list.partner.size(), Eigen::Vector3d::Zero());
  list.wall_force.assign(list.wall_particle.size(), Eigen::Vector3d::Zero());

  // 7. References for the displacement criterion.
  p.x_ref = p.x;
  p.y_ref = p.y;
  p.z_ref = p.z;
  for (auto& w : state.walls) w.position_ref = w.position, w.angle_ref = w.angle;
  update_images(model, state, ws);
  ++list.builds;
}

}  // namespace vmst::dem
