// Result files: CSV tables with trackpy-style headers, HDF5 fields and fits that read back.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "vmst/analysis/io.h"

#include "temp_path.h"

namespace vmst::analysis {
namespace {

std::string temp(const std::string& name) {
  return vmst::test_support::temp_path("analysis_" + name).string();
}

TEST(Io, TracksCsvHasTrackpyColumns) {
  ParticleTable a;
  a.id = {0, 1}, a.x = {1e-6, 2e-6}, a.y = {0, 0}, a.z = {0, 0}, a.radius = {1, 1}, a.material = {0, 0};
  ParticleTable b = a;
  b.x = {2e-6, 1.1e-6};
  const ParticleTable frames[] = {a, b};
  const Links links[] = {link_frames(a, b, LinkParams{0.5e-6})};
  const Tracks t = build_tracks(frames, links);
  const std::string path = temp("tracks.csv");
  write_tracks_csv(path, t);
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "frame,particle,x,y,z,detection");
  int rows = 0;
  while (std::getline(in, row)) ++rows;
  EXPECT_EQ(rows, 4);
  // Particle 0 (x = 1 um) moved to 1.1 um (row 1 of frame 1): same track id 0.
  EXPECT_EQ(t.ids[1][1], 0);
  EXPECT_EQ(t.ids[1][0], 1);
  std::filesystem::remove(path);
}

TEST(Io, FieldsRoundTripThroughHdf5) {
  DensityField f;
  f.r = {0, 1e-5}, f.z = {0, 1e-5, 2e-5};
  f.number = {1, 2, 3, 4, 5, 6}, f.packing = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  ShearBandProfile band;
  band.r = {5e-5};
  band.fit.push_back(ErfFit{1.2e-4, 6e-5, 1e-6, 2e-6, 0.05, 300, true});
  const std::string path = temp("fields.h5");
  {
    h5::File file(path, h5::Mode::create_truncate);
    write_h5(file.create_group("density"), f);
    write_h5(file.create_group("shear_band"), band);
  }
  h5::File file(path, h5::Mode::read_only);
  const auto n = file.group("density").read<double>("number_density");
  EXPECT_EQ(n.dims, (std::vector<hsize_t>{3, 2}));
  EXPECT_EQ(n.data, f.number);
  EXPECT_EQ(file.group("density").dataset("packing_fraction").attribute_string("units"), "1");
  EXPECT_EQ(file.group("shear_band").read<double>("z_sb").data, std::vector<double>{1.2e-4});
  EXPECT_EQ(file.group("shear_band").dataset("w_sb").attribute_string("units"), "m");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace vmst::analysis
