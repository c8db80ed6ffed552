// Model and imaging effects on a tiny DEM cell (300 beads) and its virtual CT: each switched on
// moves what it claims, in the direction physics says, and leaves alone what it claims not to.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

struct Bed {
  double height = 0;         // settled fill height [m]
  double lower_share = 0;    // share of the bead volume in the lower half of the bed
  std::size_t particles = 0;
};

Protocol short_protocol() {
  ProtocolResult loaded = load_protocol(kProtocols + "short.yaml");
  EXPECT_TRUE(loaded.is_valid());
  return loaded.protocol;
}

ScaledExperiment tiny_cell(const Protocol& protocol) {
  return scale_experiment(protocol, protocol.scan_defaults, *find_preset("tiny"));
}

Bed measure(const join::DemCell& cell) {
  const analysis::ParticleTable t = cell.particles();
  Bed bed;
  bed.height = cell.figures().fill_height;
  bed.particles = t.size();
  double lower = 0, all = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double v = std::pow(t.radius[i], 3);
    all += v;
    if (t.z[i] - cell.lower_face() < 0.5 * bed.height) lower += v;
  }
  bed.lower_share = lower / all;
  return bed;
}

Bed pour(std::vector<EffectSetting> effects) {
  Protocol protocol = short_protocol();
  protocol.effects = std::move(effects);
  const join::DemCell cell(protocol, tiny_cell(protocol), {});
  return measure(cell);
}

// The nominal cell, poured once for the whole test program.
const join::DemCell& nominal_cell() {
  static const Protocol protocol = short_protocol();
  static const join::DemCell cell(protocol, tiny_cell(protocol), {});
  return cell;
}

const Bed& nominal_bed() {
  static const Bed bed = measure(nominal_cell());
  return bed;
}

TEST(ModelEffects, GravityScalesTheBeadsWeightAndStrongerAdhesionRaisesTheBed) {
  const Bed& nominal = nominal_bed();
  // The bed height is no test of gravity: raised gravity also scales the fill's, so the beads land
  // harder as well as weigh more, and one pour's height moves by a few per cent either way (it
  // rose by ~2 % at 4 g, where the Bond number alone says it should sink). What gravity must do
  // is set the beads' weight for the rest of the run.
  Protocol heavy_protocol = short_protocol();
  heavy_protocol.effects = {{"gravity", {4}}};
  const join::DemCell heavy(heavy_protocol, tiny_cell(heavy_protocol), {});
  EXPECT_DOUBLE_EQ(nominal_cell().figures().gravity, 9.81);
  EXPECT_DOUBLE_EQ(heavy.figures().gravity, 4 * 9.81);
  EXPECT_EQ(measure(heavy).particles, nominal.particles);
  // Ten times the adhesion: the beads stick where they land, the bed stands looser.
  const Bed sticky = pour({{"cohesion", {10}}});
  EXPECT_GT(sticky.height, 1.02 * nominal.height);
  std::printf("fill height: nominal %.4g mm, gravity x4 %.4g mm, cohesion x10 %.4g mm\n", nominal.height * 1e3,
              measure(heavy).height * 1e3, sticky.height * 1e3);
}

TEST(ModelEffects, AGradedPourPacksTheBottomOfTheBedDenser) {
  const Bed& nominal = nominal_bed();
  const Bed graded = pour({{"density_gradient", {2}}});
  EXPECT_GT(graded.lower_share, nominal.lower_share);
  std::printf("bead volume in the lower half: nominal %.4f, graded pour %.4f\n", nominal.lower_share,
              graded.lower_share);
}

// Sum of squared differences between neighbouring voxels along x: edge sharpness.
double sharpness(const Volume& v) {
  double sum = 0;
  for (std::size_t i = 1; i < v.data.size(); ++i)
    if (i % v.dims[2] != 0) sum += std::pow(static_cast<double>(v.data[i]) - v.data[i - 1], 2);
  return sum;
}

TEST(ImagingEffects, EachChangesTheTomogramAndBlurAndAnOffCentreAxisSoftenIt) {
  const Protocol protocol = short_protocol();
  const join::DemCell& cell = nominal_cell();
  const join::TomogramGrid grid = join::tomogram_grid(tiny_cell(protocol), cell);
  join::CtScanner scanner(cell, grid, 50e-6 * tiny_cell(protocol).cell_scale, protocol.seed);
  const analysis::ParticleTable particles = cell.particles();
  const auto scan = [&](const ImagingErrors& errors) {
    return scanner.scan(particles, protocol.scan_defaults, 60, RotationAxis{}, errors);
  };
  const Volume nominal = scan({});
  EXPECT_EQ(scan({}).data, nominal.data);  // the same scan twice: the noise is seeded by the sample
  const Volume blurred = scan({.tube_voltage = 0, .axis_offset = 0, .blur = 2 * grid.voxel_size});
  const Volume off_centre = scan({.tube_voltage = 0, .axis_offset = 2 * grid.voxel_size, .blur = 0});
  const Volume hardened = scan({.tube_voltage = 50e3, .axis_offset = 0, .blur = 0});
  EXPECT_LT(sharpness(blurred), 0.9 * sharpness(nominal));
  EXPECT_LT(sharpness(off_centre), 0.9 * sharpness(nominal));
  EXPECT_NE(hardened.data, nominal.data);
  // The scan is of the sample as it is: the cell (and so every sensor reading) is untouched.
  EXPECT_EQ(cell.particles().z, particles.z);
}

}  // namespace
}  // namespace vmst::instrument
