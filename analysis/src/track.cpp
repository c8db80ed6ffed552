#include "vmst/analysis/track.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace vmst::analysis {
namespace {

struct Edge {
  std::uint32_t row, col;
  double cost;
};

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void join(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // smallest index as root: deterministic
  }
};

// Exact assignment of one sub-network: every row goes to one column or to the shared null
// column (cost R^2, unlimited capacity); columns take at most one row. Successive shortest
// augmenting paths (Dijkstra on reduced costs c - u_row - v_col >= 0) keep optimality after
// each augmentation, so the result is the global minimum of the Crocker-Grier objective.
struct SubnetSolver {
  std::vector<double> u, v, dist;
  std::vector<std::int32_t> match_row, match_col, pred;
  std::vector<char> done;
  std::vector<std::int32_t> touched;
  using Item = std::pair<double, std::int32_t>;
  std::vector<Item> heap;

  // adj_start/adj: CSR rows -> (col, cost), local indices; returns match_row (-1 = null).
  void solve(std::size_t rows, std::size_t cols, std::span<const std::uint32_t> adj_start,
             std::span<const std::pair<std::int32_t, double>> adj, double null_cost) {
    const std::int32_t null_col = static_cast<std::int32_t>(cols);
    u.assign(rows, 0.0);
    v.assign(cols + 1, 0.0);
    dist.assign(cols + 1, std::numeric_limits<double>::infinity());
    pred.assign(cols + 1, -1);
    done.assign(cols + 1, 0);
    match_row.assign(rows, -1);
    match_col.assign(cols, -1);
    for (std::size_t s = 0; s < rows; ++s) {
      touched.clear();
      heap.clear();
      auto relax = [&](std::int32_t row, double base, std::int32_t col, double cost) {
        const double d = base + cost - u[row] - v[col];
        if (d < dist[col]) {
          if (std::isinf(dist[col])) touched.push_back(col);
          dist[col] = d;
          pred[col] = row;
          heap.emplace_back(d, col);
          std::push_heap(heap.begin(), heap.end(), std::greater<>());
        }
      };
      auto expand = [&](std::int32_t row, double base) {
        for (std::uint32_t e = adj_start[row]; e < adj_start[row + 1]; ++e) {
          const auto [col, cost] = adj[e];
          if (!done[col]) relax(row, base, col, cost);
        }
        relax(row, base, null_col, null_cost);
      };
      expand(static_cast<std::int32_t>(s), 0.0);
      std::int32_t sink = -1;
      std::vector<std::int32_t>& settled = touched;  // settled columns are a subset of touched
      while (!heap.empty()) {
        std::pop_heap(heap.begin(), heap.end(), std::greater<>());
        const auto [d, col] = heap.back();
        heap.pop_back();
        if (done[col] || d > dist[col]) continue;
        done[col] = 1;
        if (col == null_col || match_col[col] < 0) {
          sink = col;
          break;
        }
        expand(match_col[col], d);
      }
      // Potentials: settled columns and their rows move by the slack to the sink.
      const double delta = dist[sink];
      for (std::int32_t col : settled) {
        if (done[col] && col != sink && col != null_col) {
          v[col] += dist[col] - delta;
          u[match_col[col]] += delta - dist[col];
        }
      }
      u[s] += delta;
      // Augment along the predecessor chain.
      for (std::int32_t col = sink;;) {
        const std::int32_t row = pred[col];
        const std::int32_t previous = match_row[row];
        match_row[row] = col == null_col ? -1 : col;
        if (col != null_col) match_col[col] = row;
        if (row == static_cast<std::int32_t>(s)) break;
        col = previous;
      }
      for (std::int32_t col : settled)
        dist[col] = std::numeric_limits<double>::infinity(), done[col] = 0, pred[col] = -1;
    }
  }
};

}  // namespace

std::vector<std::string> LinkParams::validate() const {
  std::vector<std::string> p;
  if (!(search_radius > 0) || !std::isfinite(search_radius))
    p.push_back("link: search_radius must be > 0 [m]");
  return p;
}

Links link_frames(const ParticleTable& from, const ParticleTable& to, const LinkParams& params) {
  if (auto p = params.validate(); !p.empty()) throw std::invalid_argument(p.front());
  const std::size_t na = from.size(), nb = to.size();
  Links out;
  out.target.assign(na, -1);
  const double r = params.search_radius, r2 = r * r;
  if (na == 0 || nb == 0) {
    out.cost = double(na) * r2;
    return out;
  }

  // Cell list of the targets (cell edge R, so candidates lie in the 27 neighbouring cells).
  double lo[3] = {to.x[0], to.y[0], to.z[0]}, hi[3] = {lo[0], lo[1], lo[2]};
  for (std::size_t j = 0; j < nb; ++j) {
    const double p[3] = {to.x[j], to.y[j], to.z[j]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  long cells[3];
  for (int a = 0; a < 3; ++a) cells[a] = std::max(1L, std::min(1L << 10, long((hi[a] - lo[a]) / r) + 1));
  auto cell_of = [&](int a, double x) {
    return std::clamp(long(std::floor((x - lo[a]) / r)), 0L, cells[a] - 1);
  };
  const std::size_t ncell = std::size_t(cells[0] * cells[1] * cells[2]);
  std::vector<std::uint32_t> start(ncell + 1, 0), order(nb);
  std::vector<std::uint32_t> cell_index(nb);
  for (std::size_t j = 0; j < nb; ++j) {
    cell_index[j] = std::uint32_t((cell_of(2, to.z[j]) * cells[1] + cell_of(1, to.y[j])) * cells[0] +
                                  cell_of(0, to.x[j]));
    ++start[cell_index[j] + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t j = 0; j < nb; ++j) order[fill[cell_index[j]]++] = std::uint32_t(j);
  }

  // Candidate edges within R, row-major (rows ascending, then columns ascending).
  std::vector<Edge> edges;
  edges.reserve(2 * na);
  for (std::size_t i = 0; i < na; ++i) {
    const double p[3] = {from.x[i], from.y[i], from.z[i]};
    long c[3];
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      const double rel = (p[a] - lo[a]) / r;
      if (rel < -1.0 || rel > double(cells[a]) + 1.0) outside = true;
      c[a] = long(std::floor(rel));
    }
    if (outside) continue;
    const std::size_t first = edges.size();
    for (long z = std::max(0L, c[2] - 1); z <= std::min(cells[2] - 1, c[2] + 1); ++z)
      for (long y = std::max(0L, c[1] - 1); y <= std::min(cells[1] - 1, c[1] + 1); ++y)
        for (long x = std::max(0L, c[0] - 1); x <= std::min(cells[0] - 1, c[0] + 1); ++x) {
          const std::size_t cell = std::size_t((z * cells[1] + y) * cells[0] + x);
          for (std::uint32_t e = start[cell]; e < start[cell + 1]; ++e) {
            const std::uint32_t j = order[e];
            const double dx = to.x[j] - p[0], dy = to.y[j] - p[1], dz = to.z[j] - p[2];
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (d2 <= r2) edges.push_back({std::uint32_t(i), j, d2});
          }
        }
    std::sort(edges.begin() + first, edges.end(), [](const Edge& a, const Edge& b) { return a.col < b.col; });
  }

  // Sub-networks: connected components over rows (0..na-1) and columns (na..na+nb-1).
  UnionFind uf(na + nb);
  for (const Edge& e : edges) uf.join(e.row, std::uint32_t(na + e.col));
  std::vector<std::uint32_t> root_id(na + nb, UINT32_MAX);
  std::size_t ncomp = 0;
  std::vector<std::uint32_t> row_comp(na, UINT32_MAX), col_comp(nb, UINT32_MAX);
  for (const Edge& e : edges) {
    const std::uint32_t root = uf.find(e.row);
    if (root_id[root] == UINT32_MAX) root_id[root] = std::uint32_t(ncomp++);
    row_comp[e.row] = root_id[root];
    col_comp[e.col] = root_id[root];
  }
  // Members of each component, in ascending index order (counting sort).
  std::vector<std::uint32_t> rs(ncomp + 1, 0), cs(ncomp + 1, 0);
  for (std::size_t i = 0; i < na; ++i)
    if (row_comp[i] != UINT32_MAX) ++rs[row_comp[i] + 1];
  for (std::size_t j = 0; j < nb; ++j)
    if (col_comp[j] != UINT32_MAX) ++cs[col_comp[j] + 1];
  std::partial_sum(rs.begin(), rs.end(), rs.begin());
  std::partial_sum(cs.begin(), cs.end(), cs.begin());
  std::vector<std::uint32_t> rows(rs.back()), cols(cs.back()), local_col(nb, 0);
  {
    std::vector<std::uint32_t> fr(rs.begin(), rs.end() - 1), fc(cs.begin(), cs.end() - 1);
    for (std::size_t i = 0; i < na; ++i)
      if (row_comp[i] != UINT32_MAX) rows[fr[row_comp[i]]++] = std::uint32_t(i);
    for (std::size_t j = 0; j < nb; ++j)
      if (col_comp[j] != UINT32_MAX)
        local_col[j] = fc[col_comp[j]] - cs[col_comp[j]], cols[fc[col_comp[j]]++] = std::uint32_t(j);
  }
  // Edges of row i are edges[edge_start[i] .. edge_start[i+1]).
  std::vector<std::uint32_t> edge_start(na + 1, 0);
  for (const Edge& e : edges) ++edge_start[e.row + 1];
  std::partial_sum(edge_start.begin(), edge_start.end(), edge_start.begin());

  std::size_t subnets = 0, largest = 0;
#pragma omp parallel reduction(+ : subnets) reduction(max : largest)
  {
    SubnetSolver solver;
    std::vector<std::uint32_t> adj_start;
    std::vector<std::pair<std::int32_t, double>> adj;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t c = 0; c < ncomp; ++c) {
      const std::size_t nr = rs[c + 1] - rs[c], nc = cs[c + 1] - cs[c];
      if (nr == 1 && nc == 1) {  // the common case: one candidate, nearer than R
        out.target[rows[rs[c]]] = cols[cs[c]];
        continue;
      }
      ++subnets;
      largest = std::max(largest, nr + nc);
      adj_start.assign(1, 0);
      adj.clear();
      for (std::size_t k = 0; k < nr; ++k) {
        const std::uint32_t i = rows[rs[c] + k];
        for (std::uint32_t e = edge_start[i]; e < edge_start[i + 1]; ++e)
          adj.emplace_back(std::int32_t(local_col[edges[e].col]), edges[e].cost);
        adj_start.push_back(std::uint32_t(adj.size()));
      }
      solver.solve(nr, nc, adj_start, adj, r2);
      for (std::size_t k = 0; k < nr; ++k)
        if (solver.match_row[k] >= 0)
          out.target[rows[rs[c] + k]] = cols[cs[c] + std::size_t(solver.match_row[k])];
    }
  }
  out.subnets = subnets;
  out.largest_subnet = largest;
  for (std::size_t i = 0; i < na; ++i) {
    const std::int64_t j = out.target[i];
    if (j < 0) {
      out.cost += r2;
      continue;
    }
    ++out.linked;
    const double dx = to.x[j] - from.x[i], dy = to.y[j] - from.y[i], dz = to.z[j] - from.z[i];
    out.cost += dx * dx + dy * dy + dz * dz;
  }
  return out;
}

Tracks build_tracks(std::span<const ParticleTable> frames, std::span<const Links> links) {
  if (!frames.empty() && links.size() + 1 != frames.size())
    throw std::invalid_argument("build_tracks: need one Links per pair of consecutive frames");
  Tracks t;
  t.ids.resize(frames.size());
  std::int64_t next_id = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    t.ids[f].assign(frames[f].size(), -1);
    if (f > 0) {
      const auto& prev = t.ids[f - 1];
      for (std::size_t i = 0; i < prev.size(); ++i)
        if (links[f - 1].target[i] >= 0) t.ids[f][std::size_t(links[f - 1].target[i])] = prev[i];
    }
    for (std::size_t i = 0; i < frames[f].size(); ++i) {
      if (t.ids[f][i] < 0) t.ids[f][i] = next_id++;
      t.frame.push_back(std::int32_t(f));
      t.particle.push_back(t.ids[f][i]);
      t.detection.push_back(std::int64_t(i));
      t.x.push_back(frames[f].x[i]);
      t.y.push_back(frames[f].y[i]);
      t.z.push_back(frames[f].z[i]);
    }
  }
  return t;
}

std::vector<ParticleTable> follow_first_frame(std::span<const ParticleTable> frames, std::span<const Links> links) {
  if (frames.empty()) return {};
  if (links.size() + 1 != frames.size())
    throw std::invalid_argument("follow_first_frame: need one Links per pair of consecutive frames");
  const double lost = std::numeric_limits<double>::quiet_NaN();
  std::vector<ParticleTable> out(frames.size());
  std::vector<std::int64_t> row(frames[0].size());  // each first-frame particle's row in frame f, -1: lost
  for (std::size_t i = 0; i < row.size(); ++i) row[i] = static_cast<std::int64_t>(i);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (f > 0)
      for (std::int64_t& r : row) {
        if (r < 0) continue;
        if (static_cast<std::size_t>(r) >= links[f - 1].target.size())
          throw std::invalid_argument("follow_first_frame: links do not match the frames' sizes");
        r = links[f - 1].target[static_cast<std::size_t>(r)];
      }
    const ParticleTable& in = frames[f];
    ParticleTable& t = out[f];
    t.id = frames[0].id;
    for (std::int64_t r : row) {
      const bool found = r >= 0;
      const auto k = static_cast<std::size_t>(found ? r : 0);
      t.x.push_back(found ? in.x[k] : lost);
      t.y.push_back(found ? in.y[k] : lost);
      t.z.push_back(found ? in.z[k] : lost);
      t.radius.push_back(found ? in.radius[k] : lost);
      t.material.push_back(found && k < in.material.size() ? in.material[k] : -1);
    }
  }
  return out;
}

std::vector<FrameComparison> compare_by_id(std::span<const ParticleTable> a, std::span<const ParticleTable> b) {
  if (a.size() != b.size()) throw std::invalid_argument("compare_by_id: the two sets hold different numbers of frames");
  // Row of each id in a table, finite positions only.
  const auto rows = [](const ParticleTable& t) {
    std::unordered_map<std::int64_t, std::size_t> r;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (std::isfinite(t.x[i]) && std::isfinite(t.y[i]) && std::isfinite(t.z[i]) && !r.emplace(t.id[i], i).second)
        throw std::invalid_argument("compare_by_id: id " + std::to_string(t.id[i]) + " twice in a frame");
    return r;
  };
  const auto at = [](const ParticleTable& t, std::size_t i) { return Eigen::Vector3d(t.x[i], t.y[i], t.z[i]); };
  std::vector<FrameComparison> out;
  if (a.empty()) return out;
  const auto a0 = rows(a[0]), b0 = rows(b[0]);
  for (std::size_t f = 0; f < a.size(); ++f) {
    const auto ra = rows(a[f]), rb = rows(b[f]);
    FrameComparison c;
    std::vector<double> distance;
    double difference = 0, own = 0;
    for (const auto& [id, i] : ra) {
      const auto j = rb.find(id);
      if (j == rb.end()) continue;
      distance.push_back((at(a[f], i) - at(b[f], j->second)).norm());
      const auto i0 = a0.find(id), j0 = b0.find(id);
      if (i0 == a0.end() || j0 == b0.end()) continue;
      const Eigen::Vector3d da = at(a[f], i) - at(a[0], i0->second), db = at(b[f], j->second) - at(b[0], j0->second);
      difference += (da - db).squaredNorm();
      own += da.squaredNorm();
      ++c.displaced;
    }
    c.compared = distance.size();
    if (!distance.empty()) {
      std::sort(distance.begin(), distance.end());
      const auto quantile = [&](double q) { return distance[static_cast<std::size_t>(q * double(distance.size() - 1) + 0.5)]; };
      c.median_distance = quantile(0.5);
      c.p90_distance = quantile(0.9);
    }
    if (c.displaced > 0) {
      c.displacement_difference_rms = std::sqrt(difference / double(c.displaced));
      c.displacement_rms = std::sqrt(own / double(c.displaced));
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace vmst::analysis
