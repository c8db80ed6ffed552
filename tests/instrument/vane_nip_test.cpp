// The quick reference run's DEM fault (12.81 deg): two beads, 27.7 and 18.6 um, spanned the
// 40 um gap between a fixed lower vane's tip face and the turning capillary at a slant; the wall
// dragged the outer bead towards the radial line through the inner one, which friction on the
// tip face held, and the column was squeezed until an overlap reached the DEM's limit (5 % of a
// diameter). Here such columns stand alone at a vane tip of the quick cell with vmst's laws:
// eight starts (how hard the beads are pressed together, how high the outer one sits), the wall
// turned through 6.9 deg, past the point where the column is radial.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "vmst/dem/cells.h"
#include "vmst/dem/contact/registry.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/join/material_laws.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

using GlassLaws = dem::contact::ContactLawParams<dem::contact::HertzAdhesiveParams>;


// The column at the tip of the lower vane at angle 0 (tip face x = R - gap): bead A on the
// piston face against the tip face, bead B on the face against the capillary, behind A in the
// wall's direction of travel and pressed onto A by `preload` of overlap. The capillary turns at
// the quick run's wall speed through `angle`.
dem::RunReport squeeze(const GlassLaws& laws, const dem::TorsionCellGeometry& g, double angle, double preload, double lift) {
  dem::TorsionCellParams cp;
  cp.geometry = g;
  cp.particle_count = 2;
  cp.sizes = dem::SizeDistribution::from_x10_x50_x90(20e-6, 30e-6, 40e-6);
  dem::TorsionCell cell = dem::make_torsion_cell(cp, dem::contact::make_contact_model(laws));
  cell.model.integration.gravity = Eigen::Vector3d(0, 0, -9.81);
  const double r_a = 13.85e-6, r_b = 9.3e-6, R = g.cylinder_radius, tip = R - g.gap;
  const Eigen::Vector3d a(tip + r_a, 0, g.lower_z + r_a);
  // B on the circle rho = R - r_b at the angle phi < 0 where |AB| = r_a + r_b - preload.
  const auto b_at = [&](double phi) {
    return Eigen::Vector3d((R - r_b) * std::cos(phi), (R - r_b) * std::sin(phi), g.lower_z + r_b + lift);
  };
  double lo = -0.5, hi = 0;  // |AB| falls as phi rises to 0
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    ((b_at(mid) - a).norm() > r_a + r_b - preload ? lo : hi) = mid;
  }
  dem::ParticleState beads;
  beads.add_sphere(0, a, r_a, 2500, 0);
  beads.add_sphere(1, b_at(lo), r_b, 2500, 0);
  cell.state.particles = std::move(beads);
  const double omega = 0.0174 / R;  // the quick run's wall travel per step over its dt
  for (auto body : {cell.bodies.cylinder, cell.bodies.upper_piston}) cell.state.walls[body].angular_velocity = omega;
  dem::Workspace ws(cell.model, cell.state, 1);
  dem::refresh(cell.model, cell.state, ws);
  return dem::run(cell.model, cell.state, ws, std::llround(angle / omega / ws.time_step));
}

struct QuickCell {
  dem::TorsionCellGeometry geometry;
  GlassLaws laws;
  double largest_bead = 0;  // the protocol's largest bead (x90) [m]
};

QuickCell quick_cell() {
  const ProtocolResult loaded = load_protocol(kProtocols + "reference.yaml");
  EXPECT_TRUE(loaded.is_valid());
  const Protocol& protocol = loaded.protocol;
  const Preset& quick = *find_preset("quick");
  const PlanSummary plan = summarize(protocol, expand_for(protocol, quick), quick, time_compression_for(quick));
  QuickCell q;
  q.geometry = join::cell_geometry(protocol, plan.scaled);
  const Sample& sample = protocol.sample;
  const double x50 = sample.size.median();
  q.largest_bead = sample.size.largest();
  join::MaterialLawsInput input;
  input.x50 = x50;
  input.highest_stress = 500;  // the protocol's one load
  input.overlap_fraction = join::DemCellParams{}.overlap_fraction;
  q.laws = std::get<GlassLaws>(join::material_laws(
      sample.material, join::nominal_sample_model(sample.material, x50, protocol.limits.min_stress), input).params);
  return q;
}

// Across a gap of one largest bead (vmst's cell until session 10) and flat tips most columns
// lock, whichever rolling arm: measured over 21 starts, 11 faults with vmst's arm sqrt(2 r_eff xi)
// on the softened overlap and 8 with it scaled to real glass's (E_el/E)^(1/3) (so the arm is not
// what locks them). With pointed tips none of the 21 faulted with either arm (largest overlap
// 0.6 % and 2.6 % of a diameter). vmst's cell now has flat tips and a gap of two largest beads,
// which no two beads span (join::cell_geometry); the test sets tip shape and gap itself. (A lower
// piston held by a slip clutch instead of fixed, at the torque of a fully yielded plane with
// friction 1 at 500 Pa, was tried in session 10: no column faulted, but the locked columns
// dragged the piston 3.8 deg of the wall's 6.9, a jam that turns the lower piston, not a cure.)
TEST(VaneNip, ColumnsLockAtAFlatVaneTipAndPassAPointedOne) {
  const QuickCell q = quick_cell();  // (its own gap, two beads, is CellGeometry's test)
  for (const bool pointed : {false, true}) {
    dem::TorsionCellGeometry g = q.geometry;
    g.gap = q.largest_bead;
    g.pointed_vane_tips = pointed;
    int faults = 0;
    double largest = 0;
    for (const double preload : {1e-8, 2e-8})
      for (const double lift : {0.0, 3e-6, 4e-6, 6e-6}) {
        const dem::RunReport r = squeeze(q.laws, g, 0.12, preload, lift);
        faults += r.failure.has_failed();
        largest = std::max(largest, r.max_overlap_fraction);
        if (pointed) {
          EXPECT_FALSE(r.failure.has_failed()) << r.failure.message() << " lift " << lift;
        }
      }
    std::printf("%s tips: %d of 8 columns faulted, largest overlap %.4f of a diameter\n", pointed ? "pointed" : "flat",
                faults, largest);
    if (!pointed) {
      EXPECT_GE(faults, 4) << "the flat tip locks columns (the test's premise)";
    }
  }
}

// join::cell_geometry's gap on each preset: the chapter's 0.1 mm in its own cell; two x90 in the
// quick cell, where the vanes still reach 2/3 of the radius; in the tiny cell, a few beads across,
// one largest bead, so that the vanes keep their reach.
TEST(CellGeometry, TheGapIsOneNoTwoBeadsSpanWhereTheVanesStillGripTheBed) {
  const auto geometry = [](const std::string& file, const char* preset) {
    const ProtocolResult loaded = load_protocol(kProtocols + file);
    EXPECT_TRUE(loaded.is_valid());
    const Preset& p = *find_preset(preset);
    const PlanSummary plan = summarize(loaded.protocol, expand_for(loaded.protocol, p), p, time_compression_for(p));
    return std::pair(join::cell_geometry(loaded.protocol, plan.scaled), loaded.protocol.sample.size.largest());
  };
  const auto [full, full_largest] = geometry("reference.yaml", "full");
  EXPECT_DOUBLE_EQ(full.gap, 0.1e-3);
  EXPECT_GT(full.gap, 2 * full_largest);
  const auto [quick, quick_largest] = geometry("reference.yaml", "quick");
  EXPECT_DOUBLE_EQ(quick.gap, 2 * quick_largest);
  EXPECT_GE(quick.cylinder_radius - quick.gap, 2.0 / 3 * quick.cylinder_radius);
  for (const char* file : {"short.yaml", "diagnose_tiny.yaml"}) {
    SCOPED_TRACE(file);
    const auto [tiny, tiny_largest] = geometry(file, "tiny");
    EXPECT_DOUBLE_EQ(tiny.gap, tiny_largest);
    EXPECT_GT(tiny.cylinder_radius - 2 * tiny_largest, 0.0);  // two would fit, but leave short vanes
    EXPECT_LT(tiny.cylinder_radius - 2 * tiny_largest, 2.0 / 3 * tiny.cylinder_radius);
  }
}

}  // namespace
}  // namespace vmst::instrument
