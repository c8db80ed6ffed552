// The diagnosis in two figures: every observable measured and modelled before and after, in
// units of its sigma about the base model, and the discrepancy map (chi^2 per observable of
// each group x step x height third of the fitted data).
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

  analysis::Series measured{"measured", {}, {}, true, {}}, before{"model before", {}, {}, false, {}},
      after{"model after", {}, {}, false, {}}, held{"held out (measured)", {}, {}, true, {}};
  for (std::size_t i = 0; i < m.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    const double x = static_cast<double>(i);
    analysis::Series& data = report.held_out[i] ? held : measured;
    data.x.push_back(x), data.y.push_back((m.values[i] - report.base(k)) / report.sigma(k));
    before.x.push_back(x), before.y.push_back(0);
    after.x.push_back(x), after.y.push_back((report.fitted(k) - report.base(k)) / report.sigma(k));
  }
  std::string title = "observables about the base model:";
  std::string last;
  for (std::size_t i = 0; i < m.size(); ++i)
    if (m.keys[i].group != last) {
      last = m.keys[i].group;
      title.append(" ").append(std::to_string(i)).append(" ").append(last);  // append: GCC 12's -Wrestrict on +
    }
  const analysis::Series lines[] = {before, after, measured, held};
  analysis::plot_lines(out + "observables.png", {title, "observable index", "(value - base) / sigma [-]", 1400, 620},
                       lines);

  // The map: columns are steps, rows group x third.
  std::map<std::string, int> row_of;
  int steps = 0;
  for (const analysis::MisfitCell& c : report.cells) {
    row_of.emplace(c.group, 0);
    steps = std::max(steps, c.step + 1);
  }
  std::string rows = "discrepancy map, rows (3 each, bottom third first):";
  int r = 0;
  for (auto& [group, row] : row_of) {
    row = 3 * r++;
    rows.append(" ").append(group);
  }
  std::vector<double> x, y;
  for (int s = 0; s < steps; ++s) x.push_back(s);
  for (int k = 0; k < 3 * r; ++k) y.push_back(k);
  std::vector<double> values(x.size() * y.size(), std::numeric_limits<double>::quiet_NaN());
  for (const analysis::MisfitCell& c : report.cells)
    if (c.count > 0)
      values[static_cast<std::size_t>(row_of[c.group] + c.region) * x.size() + static_cast<std::size_t>(c.step)] =
          c.chi2 / c.count;
  if (!x.empty() && !y.empty())
    analysis::plot_map(out + "discrepancy_map.png", {rows, "step", "group x third", 1100, 700}, x, y, values,
                       "chi^2 per observable");
}

}  // namespace vmst::instrument::diagnose
