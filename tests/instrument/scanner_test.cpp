// The instrument's streamed scanner (frames to a temporary NXtomo file, slabs reconstructed from
// the rows they need) against the scan in memory (acquire, corrected_line_integrals,
// reconstruct_volume) of the same recipe, on a tiny cell with an imaging error switched on.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/plan_summary.h"
#include "vmst/xray/reconstruct.h"

namespace vmst::instrument {
namespace {

// Beads on a loose square lattice in the cell instead of a pour (the pour took minutes on a
// loaded machine): the scan, not the packing, is under test.
analysis::ParticleTable lattice(const dem::TorsionCellGeometry& g, double diameter) {
  analysis::ParticleTable t;
  const double pitch = 1.5 * diameter, reach = g.cylinder_radius - g.gap - diameter;
  for (int layer = 0; layer < 3; ++layer) {
    for (double x = -reach; x <= reach; x += pitch) {
      for (double y = -reach; y <= reach; y += pitch) {
        if (std::hypot(x, y) > reach) continue;
        t.id.push_back(static_cast<std::int64_t>(t.id.size()));
        t.x.push_back(x), t.y.push_back(y), t.z.push_back(g.lower_z + g.vane_height + (layer + 1) * pitch);
        t.radius.push_back(0.5 * diameter);
        t.material.push_back(0);
      }
    }
  }
  return t;
}

TEST(CtScanner, TheStreamedScanIsTheScanInMemory) {
  const ProtocolResult loaded = load_protocol(std::string(VMST_SOURCE_DIR) + "/protocols/short.yaml");
  ASSERT_TRUE(loaded.is_valid());
  const Protocol& protocol = loaded.protocol;
  const ScaledExperiment tiny = scale_experiment(protocol, protocol.scan_defaults, *find_preset("tiny"));
  const join::DemCell cell(protocol, tiny, {}, lattice(join::cell_geometry(protocol, tiny), protocol.sample.size.median()));
  const join::TomogramGrid grid = join::tomogram_grid(tiny, cell);
  const auto scratch = std::filesystem::temp_directory_path() / ("vmst_scanner_" + std::to_string(getpid()));
  std::filesystem::create_directories(scratch);
  join::CtScanner scanner(cell, grid, 50e-6 * tiny.cell_scale, protocol.seed, scratch.string());
  const analysis::ParticleTable particles = cell.particles();
  const ImagingErrors errors{.spectral_variance = 0, .axis_offset = 1.5 * grid.voxel_size, .blur = 0};
  constexpr std::int64_t kViews = 24;
  ScanSettings settings = protocol.scan_defaults;
  const join::ScanRecipe recipe = scanner.recipe(particles, settings, kViews, errors);
  const xray::Radiographs frames = xray::acquire(recipe.scene, recipe.acquisition);
  const std::vector<float> expected =
      xray::reconstruct_volume(recipe.geometry, recipe.reconstruction, xray::corrected_line_integrals(frames));
  for (const bool keep : {false, true}) {
    SCOPED_TRACE(keep);
    settings.keep_projections = keep;
    const Volume streamed = scanner.scan(particles, settings, kViews, errors);
    const ProjectionStack kept = scanner.radiographs().value();
    ASSERT_EQ(streamed.data.size(), expected.size());
    EXPECT_EQ(streamed.dims, (std::array<std::uint64_t, 3>{static_cast<std::uint64_t>(grid.nz),
                                                           static_cast<std::uint64_t>(grid.nx),
                                                           static_cast<std::uint64_t>(grid.nx)}));
    double worst = 0, peak = 0;
    for (std::size_t k = 0; k < expected.size(); ++k) {
      worst = std::max(worst, std::fabs(static_cast<double>(streamed.data[k]) - expected[k]));
      peak = std::max(peak, std::fabs(static_cast<double>(expected[k])));
    }
    EXPECT_GT(peak, 100.0);  // beads and walls are there (1/m)
    EXPECT_EQ(worst, 0.0) << "of a peak " << peak << " 1/m";  // float32 counts: the same line integrals

    // The kept frames are the detector's, bit for bit: projections, flats, darks in that order.
    const std::size_t frame = static_cast<std::size_t>(frames.rows) * static_cast<std::size_t>(frames.columns);
    const std::size_t projections = keep ? kViews : 1, flats = keep ? frames.flats.size() / frame : 1,
                      darks = keep ? frames.darks.size() / frame : 1;
    ASSERT_EQ(kept.dims[0], projections + flats + darks);
    std::vector<float> want(frames.projections.begin(), frames.projections.begin() + static_cast<std::ptrdiff_t>(projections * frame));
    want.insert(want.end(), frames.flats.begin(), frames.flats.begin() + static_cast<std::ptrdiff_t>(flats * frame));
    want.insert(want.end(), frames.darks.begin(), frames.darks.begin() + static_cast<std::ptrdiff_t>(darks * frame));
    EXPECT_EQ(kept.data, want);
    EXPECT_EQ(kept.rotation_angle.at(projections - 1), frames.angles.at(projections - 1));
    EXPECT_EQ(kept.image_key.front(), 0);
    EXPECT_EQ(kept.image_key.back(), 2);
  }
  EXPECT_TRUE(std::filesystem::is_empty(scratch)) << "the temporary frames are removed";
  std::filesystem::remove_all(scratch);
}

}  // namespace
}  // namespace vmst::instrument
