// The prepared bed of the DEM cell fills the cell to the protocol's height (scaled by the preset).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

TEST(PouredBed, SettledFillHeightMatchesTheProtocolWithinTenPercent) {
  // The 2 mm cell of the protocol scaled to ~500 beads (9 x50 wide): a bed that settles in seconds.
  for (const char* file : {"short.yaml"}) {
    ProtocolResult loaded = load_protocol(kProtocols + file);
    ASSERT_TRUE(loaded.is_valid());
    const Protocol& protocol = loaded.protocol;
    Preset tiny = *find_preset("tiny");
    tiny.particles = 500;
    const ScaledExperiment scaled = scale_experiment(protocol, protocol.scan_defaults, tiny);
    join::DemCell cell(protocol, scaled, {});
    const auto table = cell.particles();
    double solid = 0;
    for (double r : table.radius) solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const double area = std::numbers::pi / 4 * scaled.cell_diameter * scaled.cell_diameter;
    std::printf("%s: %zu beads (planned %.0f), fill %.4g mm (planned %.4g mm), packing %.3f\n", file, table.size(),
                scaled.particles, cell.figures().fill_height * 1e3, scaled.fill_height * 1e3,
                solid / (area * cell.figures().fill_height));
    EXPECT_NEAR(static_cast<double>(table.size()), tiny.particles, 0.02 * tiny.particles);
    EXPECT_NEAR(cell.figures().fill_height / scaled.fill_height, 1.0, 0.1);
  }
}

// A bed still falling when the fill's step guard runs out is an error, not a sample: it names the
// guard. (Before, the fill ended there silently, and a stiffened pour was shorn of its settling.)
TEST(PouredBed, ABedStillMovingAtTheFillsGuardIsAnError) {
  ProtocolResult loaded = load_protocol(kProtocols + "short.yaml");
  ASSERT_TRUE(loaded.is_valid());
  const Protocol& protocol = loaded.protocol;
  const ScaledExperiment scaled = scale_experiment(protocol, protocol.scan_defaults, *find_preset("tiny"));
  join::DemCellParams params;
  params.max_fill_steps = 2000;  // the beads are still in the air
  try {
    join::DemCell cell(protocol, scaled, params);
    FAIL() << "a falling bed was taken as the sample";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("still moved after 2000 DEM steps (max_fill_steps)"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vmst::instrument
