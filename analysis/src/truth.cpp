#include "vmst/analysis/truth.h"

#include <cmath>
#include <numbers>
#include <unordered_map>
#include <unordered_set>

namespace vmst::analysis {

DetectionScore score_detection(const ParticleTable& truth, const ParticleTable& found, double gate) {
  DetectionScore s;
  s.truth = truth.size(), s.found = found.size();
  s.truth_id.assign(found.size(), -1);
  const Links match = link_frames(truth, found, LinkParams{gate});
  std::array<double, 3> sum{}, sum2{};
  double dd = 0, dv = 0;
  for (std::size_t t = 0; t < truth.size(); ++t) {
    const std::int64_t f = match.target[t];
    if (f < 0) continue;
    ++s.matched;
    s.truth_id[std::size_t(f)] = truth.id[t];
    const double e[3] = {found.x[f] - truth.x[t], found.y[f] - truth.y[t], found.z[f] - truth.z[t]};
    for (int a = 0; a < 3; ++a) sum[a] += e[a], sum2[a] += e[a] * e[a];
    dd += 2.0 * (found.radius[f] - truth.radius[t]);
    dv += std::pow(found.radius[f] / truth.radius[t], 3) - 1.0;
  }
  s.recall = s.truth ? double(s.matched) / double(s.truth) : 0.0;
  s.precision = s.found ? double(s.matched) / double(s.found) : 0.0;
  if (s.matched) {
    const double m = double(s.matched);
    for (int a = 0; a < 3; ++a) s.bias[a] = sum[a] / m, s.rms[a] = std::sqrt(sum2[a] / m);
    s.diameter_bias = dd / m, s.volume_bias = dv / m;
  }
  return s;
}

LinkScore score_links(const Links& links, std::span<const std::int64_t> true_a,
                      std::span<const std::int64_t> true_b) {
  LinkScore s;
  s.rows = links.target.size();
  std::unordered_set<std::int64_t> present(true_b.begin(), true_b.end());
  for (std::size_t i = 0; i < s.rows; ++i) {
    const bool linkable = true_a[i] >= 0 && present.count(true_a[i]);
    s.linkable += linkable;
    const std::int64_t j = links.target[i];
    if (j < 0) continue;
    ++s.links;
    const bool correct = true_a[i] >= 0 && true_a[i] == true_b[std::size_t(j)];
    s.correct += correct;
    s.correct_linkable += correct && linkable;
  }
  s.efficiency = s.rows ? double(s.links) / double(s.rows) : 0.0;
  s.purity = s.links ? double(s.correct) / double(s.links) : 0.0;
  s.correct_of_linkable = s.linkable ? double(s.correct_linkable) / double(s.linkable) : 0.0;
  return s;
}

std::size_t id_switches(const Tracks& tracks, std::span<const std::vector<std::int64_t>> true_ids) {
  std::unordered_map<std::int64_t, std::int64_t> last;  // track -> last true id seen
  std::size_t switches = 0;
  for (std::size_t r = 0; r < tracks.size(); ++r) {
    const std::int64_t truth = true_ids[std::size_t(tracks.frame[r])][std::size_t(tracks.detection[r])];
    if (truth < 0) continue;
    auto [it, inserted] = last.emplace(tracks.particle[r], truth);
    if (!inserted && it->second != truth) ++switches, it->second = truth;
  }
  return switches;
}

}  // namespace vmst::analysis
