// The diagnosis in two figures: every observable measured and modelled before and after, in
// units of its sigma about the base model, and the discrepancy map (chi^2 per observable of
// each group x step x height third of the fitted data).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "vmst/analysis/figures.h"
#include "vmst/instrument/diagnose.h"

namespace vmst::instrument::diagnose {

void write_figures(const DiagnoseReport& report, const std::string& directory) {
  std::filesystem::create_directories(directory);
  const std::string out = directory + "/";
  const analysis::Observables& m = report.measured;

  // Each group's observables together (the layout interleaves groups step by step), groups in
  // the order they first appear, each in its layout order.
  std::map<std::string, std::size_t> first_seen;
  for (std::size_t i = 0; i < m.size(); ++i) first_seen.emplace(m.keys[i].group, first_seen.size());
  std::vector<std::size_t> order(m.size());
  for (std::size_t i = 0; i < m.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return first_seen[m.keys[a].group] < first_seen[m.keys[b].group]; });

  analysis::Series measured{"measured", {}, {}, true, {}}, before{"model before", {}, {}, false, {}},
      after{"model after", {}, {}, false, {}}, held{"held out (measured)", {}, {}, true, {}};
  analysis::Axes axes{"observables, measured and modelled, about the base model in units of each one's sigma",
                      "observable (grouped; each group's last step held out)", "(value - base) / sigma [-]", 1400,
                      620};
  axes.y_symmetric_log = true;
  for (std::size_t n = 0; n < order.size(); ++n) {
    const std::size_t i = order[n];
    const auto k = static_cast<Eigen::Index>(i);
    const double x = static_cast<double>(n);
    analysis::Series& data = report.held_out[i] ? held : measured;
    data.x.push_back(x), data.y.push_back((m.values[i] - report.base(k)) / report.sigma(k));
    before.x.push_back(x), before.y.push_back(0);
    after.x.push_back(x), after.y.push_back((report.fitted(k) - report.base(k)) / report.sigma(k));
    if (n == 0 || m.keys[i].group != m.keys[order[n - 1]].group) axes.x_marks.emplace_back(x, m.keys[i].group);
  }
  const analysis::Series lines[] = {before, after, measured, held};
  analysis::plot_lines(out + "observables.png", axes, lines);

  // The map: columns are steps, rows group x third (log scale: one group may carry decades more).
  std::map<std::string, int> row_of;
  int steps = 0;
  for (const analysis::MisfitCell& c : report.cells) {
    row_of.emplace(c.group, 0);
    steps = std::max(steps, c.step + 1);
  }
  analysis::Axes map_axes{"discrepancy map, fitted data: chi^2 per observable of each group, step and third of "
                          "the group's positions (rows bottom to top: lower, middle, upper; white: none there)",
                          "step", "", 1100, 760};
  int r = 0;
  for (auto& [group, row] : row_of) {
    row = 3 * r++;
    map_axes.y_categories.insert(map_axes.y_categories.end(), {"", group, ""});
  }
  for (int s = 0; s < steps; ++s) map_axes.x_categories.push_back("step " + std::to_string(s));
  std::vector<double> x, y;
  for (int s = 0; s < steps; ++s) x.push_back(s);
  for (int k = 0; k < 3 * r; ++k) y.push_back(k);
  std::vector<double> values(x.size() * y.size(), std::numeric_limits<double>::quiet_NaN());
  for (const analysis::MisfitCell& c : report.cells)
    if (c.count > 0)
      values[static_cast<std::size_t>(row_of[c.group] + c.region) * x.size() + static_cast<std::size_t>(c.step)] =
          std::log10(std::max(c.chi2 / c.count, 1e-3));
  if (!x.empty() && !y.empty())
    analysis::plot_map(out + "discrepancy_map.png", map_axes, x, y, values, "log10 chi^2 per observable");
}

}  // namespace vmst::instrument::diagnose
