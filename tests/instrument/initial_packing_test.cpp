// Starting the DEM from a measured first tomogram (issue 9): placing found particles in the
// cell (drops, duplicates, overlaps and walls against hand-computed cases), and a run started
// from a tiny session's segmented packing, which must match the segmentation within a fraction
// of a voxel before the relaxation and then carry out its protocol.
#include "vmst/instrument/join/initial_packing.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "report_session.h"
#include "vmst/analysis/truth.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/join/prepared_run.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;

analysis::ParticleTable table(std::initializer_list<std::array<double, 4>> rows) {
  analysis::ParticleTable t;
  std::int64_t id = 10;
  for (const auto& r : rows) {
    t.id.push_back(id++);
    t.x.push_back(r[0]), t.y.push_back(r[1]), t.z.push_back(r[2]), t.radius.push_back(r[3]);
    t.material.push_back(-1);
  }
  return t;
}

dem::TorsionCellGeometry cell_of_radius(double radius) {
  dem::TorsionCellGeometry g;
  g.cylinder_radius = radius;
  g.lower_z = 0;
  g.vane_count = 0;  // a flat piston, except where a test puts vanes
  return g;
}

int vmst_run(std::initializer_list<std::string> words) {
  std::vector<std::string> storage(words);
  std::vector<const char*> argv{"vmst"};
  for (const auto& word : storage) argv.push_back(word.c_str());
  return cli::run(static_cast<int>(argv.size()), argv.data());
}

join::InitialPackingParams fixed_height() {
  join::InitialPackingParams p;
  p.rest_on_lower_piston = false;
  return p;
}

TEST(InitialPacking, AnOverlappingPairIsPushedApartSymmetricallyAlongItsLineOfCentres) {
  // Two 10 um beads 19 um apart along x: 1 um of overlap, 0.5 um each way.
  const auto placed = join::place_packing(table({{-9.5e-6, 0, 50e-6, 10e-6}, {9.5e-6, 0, 50e-6, 10e-6}}),
                                          cell_of_radius(100e-6), fixed_height());
  ASSERT_EQ(placed.taken(), 2u);
  const auto& p = placed.particles;
  EXPECT_NEAR(p.x[1] - p.x[0], 20e-6, 2 * 1e-4 * 20e-6);
  EXPECT_LE(p.x[1] - p.x[0], 20e-6 * (1 + 1e-4));
  EXPECT_NEAR(p.x[0], -p.x[1], 1e-15);  // symmetric
  EXPECT_DOUBLE_EQ(p.y[0], 0);
  EXPECT_DOUBLE_EQ(p.z[0], 50e-6);
  EXPECT_LE(placed.max_overlap, 1e-4);
  EXPECT_NEAR(placed.max_shift, 0.5e-6, 0.01e-6);
}

TEST(InitialPacking, OutsideBeadsAndBeadsFoundTwiceAreDroppedAndCounted) {
  const auto placed = join::place_packing(table({{0, 0, 50e-6, 10e-6},            // kept
                                                 {2e-6, 0, 50e-6, 8e-6},          // inside the first: found twice
                                                 {101e-6, 0, 50e-6, 10e-6},       // centre outside the capillary
                                                 {0, 40e-6, -1e-6, 10e-6},        // centre below the piston face
                                                 {0, -50e-6, 50e-6, 10e-6}}),     // kept
                                          cell_of_radius(100e-6), fixed_height());
  EXPECT_EQ(placed.found, 5u);
  EXPECT_EQ(placed.dropped_outside, 2u);
  EXPECT_EQ(placed.dropped_duplicate, 1u);
  ASSERT_EQ(placed.taken(), 2u);
  EXPECT_EQ(placed.particles.id[0], 10);  // the larger of the pair stays
  EXPECT_EQ(placed.particles.id[1], 14);
}

TEST(InitialPacking, BeadsCrossingTheCapillaryOrThePistonFaceAreMovedInside) {
  const auto placed = join::place_packing(table({{95e-6, 0, 50e-6, 10e-6}, {0, 0, 6e-6, 10e-6}}),
                                          cell_of_radius(100e-6), fixed_height());
  ASSERT_EQ(placed.taken(), 2u);
  EXPECT_NEAR(placed.particles.x[0], 90e-6, 1e-15);
  EXPECT_NEAR(placed.particles.z[1], 10e-6, 1e-15);
}

TEST(InitialPacking, ABeadInAVaneIsMovedOutOfItsNearestFace) {
  dem::TorsionCellGeometry g = cell_of_radius(100e-6);
  g.vane_count = 4, g.vane_height = 30e-6, g.vane_thickness = 20e-6, g.gap = 10e-6;
  // On vane 0 (along +x, |y| < 10 um, z < 30 um): centre 4 um above its top, 5 um deep;
  // centre inside vane 1 (along +y) 2 um from its side x = -10 um.
  const auto placed = join::place_packing(table({{50e-6, 0, 34e-6, 9e-6}, {-8e-6, 50e-6, 20e-6, 9e-6}}), g,
                                          fixed_height());
  ASSERT_EQ(placed.taken(), 2u);
  EXPECT_NEAR(placed.particles.z[0], 39e-6, 1e-12);
  EXPECT_NEAR(placed.particles.x[0], 50e-6, 1e-12);
  EXPECT_NEAR(placed.particles.x[1], -19e-6, 1e-12);
  EXPECT_NEAR(placed.particles.y[1], 50e-6, 1e-12);
  EXPECT_NEAR(placed.particles.z[1], 20e-6, 1e-12);
}

TEST(InitialPacking, TheBedIsPutOnTheLowerPistonFace) {
  join::InitialPackingParams params;
  params.rest_on_lower_piston = true;
  const auto placed = join::place_packing(table({{0, 0, 210e-6, 10e-6}, {0, 30e-6, 240e-6, 10e-6}}),
                                          cell_of_radius(100e-6), params);
  EXPECT_NEAR(placed.z_shift, -200e-6, 1e-15);
  EXPECT_NEAR(placed.particles.z[0], 10e-6, 1e-15);
  EXPECT_NEAR(placed.particles.z[1], 40e-6, 1e-15);
}

// A tiny synthetic session (beads of 14 voxels, report_session.h), segmented, starts the runs.
const char* kStarted = R"(name: started
seed: 7
sample:
  material: glass_beads
  size: {uniform: [30.5 um, 30.8 um]}
  cell_diameter: 2 mm
  fill_height: 2 mm
scan: {projections: 400, voxel: 4 um}
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.5 kPa/s, tolerance: 0.05 kPa, settle: 4 s}
  - shear: {by: 0.5 deg, velocity: 0.5 deg/s}
  - scan
)";

class StartedRun : public ::testing::Test {
 protected:
  // The synthetic bed has no vanes under it: it lies just above the vane tops of the tiny
  // preset's cell (x50 high) and is taken where it was found (a vmst session's frame).
  static report::testing::TinySession above_the_vanes() {
    report::testing::TinySession t;
    t.centre_z = 0.5 * t.height * t.voxel + 32e-6;
    return t;
  }
  void SetUp() override {
    fs::remove_all(started);
    report::testing::write_tiny_session(measured.string(), tiny);
  }
  void TearDown() override {
    fs::remove_all(measured);
    fs::remove_all(started);
  }
  const report::testing::TinySession tiny = above_the_vanes();
  const fs::path measured = fs::temp_directory_path() / ("vmst_packing_measured_" + std::to_string(::getpid()));
  const fs::path started = fs::temp_directory_path() / ("vmst_packing_started_" + std::to_string(::getpid()));
};

// Before the relaxation every placed bead is where the segmentation found it, within a fraction
// of a voxel, and the found ones are where the truth is.
TEST_F(StartedRun, ThePackingIsTheSegmentedOneWithinAFractionOfAVoxel) {
  const analysis::ParticleTable found = join::first_tomogram_particles(measured.string());
  ASSERT_GT(found.size(), 50u);
  const ProtocolResult parsed = parse_protocol(kStarted, "started.yaml");
  ASSERT_TRUE(parsed.is_valid()) << parsed.problems.front().to_string();
  join::PrepareOptions options;
  options.initial_packing = measured.string();
  join::PreparedRun prepared = join::prepare_run(parsed.protocol, *find_preset("tiny"), options);
  ASSERT_TRUE(prepared.packing);
  const join::InitialPacking& packing = *prepared.packing;
  EXPECT_EQ(packing.found, found.size());
  EXPECT_EQ(packing.taken() + packing.dropped(), found.size());
  EXPECT_EQ(packing.dropped(), 0u);  // the tiny preset's cell (0.22 mm) holds the 0.16 mm session's bed
  EXPECT_EQ(prepared.cell->figures().particles, packing.taken());
  EXPECT_EQ(prepared.metadata.parameter("initial_packing.taken"), static_cast<double>(packing.taken()));

  const double voxel = tiny.voxel;
  for (std::size_t i = 0; i < packing.taken(); ++i) {
    const auto at = std::find(found.id.begin(), found.id.end(), packing.particles.id[i]) - found.id.begin();
    ASSERT_LT(static_cast<std::size_t>(at), found.size());
    const double moved = std::hypot(packing.particles.x[i] - found.x[at], packing.particles.y[i] - found.y[at],
                                    packing.particles.z[i] - packing.z_shift - found.z[at]);
    EXPECT_LT(moved, 0.25 * voxel) << "particle " << packing.particles.id[i];
    EXPECT_DOUBLE_EQ(packing.particles.radius[i], found.radius[at]);
  }
  EXPECT_LE(packing.max_overlap, 1e-4);
  const analysis::DetectionScore score =
      analysis::score_detection(read_truth(measured.string(), 1).particles, found, 0.5 * tiny.d * voxel);
  EXPECT_GE(score.recall, 0.99);
  for (int k = 0; k < 3; ++k) EXPECT_LT(score.rms[k], 0.25 * voxel) << "axis " << k;
  EXPECT_EQ(packing.z_shift, 0);
}

// `vmst run PROTOCOL --initial-packing SESSION`: the run proceeds from the packing (loaded, sheared, scanned),
// the summary says how many particles were taken, the scan sees them and keeps a radiograph.
TEST_F(StartedRun, VmstRunFromTheFirstTomogramLoadsShearsAndScans) {
  const fs::path protocol = measured.string() + ".yaml";
  std::ofstream(protocol) << kStarted;
  ::testing::internal::CaptureStdout();
  const int status = vmst_run({"run", protocol.string(), "--preset", "tiny", "--initial-packing",
                                    measured.string(), "-o", started.string()});
  const std::string out = ::testing::internal::GetCapturedStdout();
  fs::remove(protocol);
  ASSERT_EQ(status, 0) << out;
  const SessionInfo info = read_session_info(started.string());
  ASSERT_EQ(info.steps.size(), 3u);
  const double taken = info.metadata.required_parameter("initial_packing.taken", started.string());
  char line[128];
  std::snprintf(line, sizeof line, "%.0f found, %.0f taken, 0 dropped",
                info.metadata.required_parameter("initial_packing.found", started.string()), taken);
  EXPECT_NE(out.find(line), std::string::npos) << out;
  for (const char* row : {"set_load", "shear", "scan"}) EXPECT_NE(out.find(row), std::string::npos) << out;
  EXPECT_EQ(static_cast<double>(read_truth(started.string(), 2).particles.size()), taken);
  // The scan keeps one radiograph for the report (the protocol keeps no projections): the first
  // projection, a flat and a dark; the beads and the wall darken the projection below the
  // darkest pixel of the (noisy) flat.
  const StepRecord scan = read_step(started.string(), 2);
  ASSERT_TRUE(scan.projections);
  EXPECT_EQ(scan.projections->image_key, (std::vector<std::int32_t>{0, 1, 2}));
  const std::size_t frame = scan.projections->dims[1] * scan.projections->dims[2];
  ASSERT_EQ(scan.projections->data.size(), 3 * frame);
  const auto first = scan.projections->data.begin();
  const float darkest = *std::min_element(first, first + static_cast<std::ptrdiff_t>(frame));
  const float flat = *std::min_element(first + static_cast<std::ptrdiff_t>(frame), first + static_cast<std::ptrdiff_t>(2 * frame));
  EXPECT_LT(darkest, flat);
  // Loaded to the protocol's stress (the set_load settles within its 10 % tolerance).
  const double area = M_PI * std::pow(0.5 * info.metadata.required_parameter("cell.diameter", started.string()), 2);
  const StepRecord load = read_step(started.string(), 0);
  const SensorSeries& force = load.sensors[static_cast<int>(SensorId::normal_force)];
  ASSERT_FALSE(force.value.empty());
  EXPECT_NEAR(std::abs(force.value.back()) / area, 500, 100);
}

}  // namespace
}  // namespace vmst::instrument
