// The quick reference run's DEM fault: the capillary turns past the fixed lower piston and
// carries the bottom beads into the next lower vane, where beads spanning the gap from the vane's
// tip edge to the wall (a nip) are loaded by the turning wall until an overlap reaches the DEM's
// limit. The chapter's gap exists "to avoid jamming of single particles": it must pass the
// largest bead the DEM draws (x100 of its size table, 42.5 um here), not x90 (40 um).
#include <gtest/gtest.h>

#include "vmst/dem/walls.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

struct QuickCell {
  Protocol protocol;
  dem::TorsionCellGeometry geometry;
  double largest = 0;  // the largest diameter the DEM draws [m]
};

QuickCell quick_cell(const std::string& file) {
  QuickCell q;
  const ProtocolResult loaded = load_protocol(kProtocols + file);
  EXPECT_TRUE(loaded.is_valid());
  q.protocol = loaded.protocol;
  const Preset& quick = *find_preset("quick");
  const Timeline timeline = expand_for(q.protocol, quick);
  const PlanSummary plan = summarize(q.protocol, timeline, quick, time_compression_for(quick));
  q.geometry = join::cell_geometry(q.protocol, plan.scaled);
  q.largest = join::dem_sizes(q.protocol.sample.size).largest();
  return q;
}

TEST(VaneNip, TheGapPassesTheLargestBeadTheDemDraws) {
  for (const char* file : {"reference.yaml", "short.yaml"}) {
    const QuickCell q = quick_cell(file);
    EXPECT_GE(q.geometry.gap, q.largest) << file;
    // The vanes keep most of the radius (the band forms above them, not on the lower piston).
    EXPECT_GT(q.geometry.cylinder_radius - q.geometry.gap, 0.8 * q.geometry.cylinder_radius) << file;
  }
}

}  // namespace
}  // namespace vmst::instrument
