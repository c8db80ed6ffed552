#include "vmst/analysis/io.h"

#include <cstdio>
#include <memory>
#include <stdexcept>

namespace vmst::analysis {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using CFile = std::unique_ptr<std::FILE, FileCloser>;

CFile open_for_writing(const std::string& path) {
  CFile f(std::fopen(path.c_str(), "w"));
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  return f;
}

void finish(CFile f, const std::string& path) {
  if (std::ferror(f.get()) || std::fclose(f.release()) != 0)
    throw std::runtime_error(path + ": write failed");
}

h5::WriteOptions units(const char* u) {
  return h5::WriteOptions{u, {}, 4};
}

}  // namespace

void write_particles_csv(const std::string& path, const Segmentation& seg, int frame) {
  CFile f = open_for_writing(path);
  std::fprintf(f.get(), "frame,particle,x,y,z,diameter,volume,voxels,sphericity,i0,j0,k0,i1,j1,k1\n");
  const ParticleTable& t = seg.particles;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto& b = seg.bounding_box[i];
    std::fprintf(f.get(), "%d,%lld,%.9g,%.9g,%.9g,%.6g,%.6g,%lld,%.4f,%d,%d,%d,%d,%d,%d\n", frame,
                 (long long)t.id[i], t.x[i], t.y[i], t.z[i], 2 * t.radius[i], seg.volume[i],
                 (long long)seg.voxel_count[i], seg.sphericity[i], b[0], b[1], b[2], b[3], b[4], b[5]);
  }
  finish(std::move(f), path);
}

void write_tracks_csv(const std::string& path, const Tracks& tracks) {
  CFile f = open_for_writing(path);
  std::fprintf(f.get(), "frame,particle,x,y,z,detection\n");
  for (std::size_t r = 0; r < tracks.size(); ++r)
    std::fprintf(f.get(), "%d,%lld,%.9g,%.9g,%.9g,%lld\n", tracks.frame[r], (long long)tracks.particle[r],
                 tracks.x[r], tracks.y[r], tracks.z[r], (long long)tracks.detection[r]);
  finish(std::move(f), path);
}

void write_h5(const h5::Object& group, const ShearBandProfile& band) {
  std::vector<double> z, w, sz, sw, rms;
  std::vector<std::int64_t> n;
  for (const auto& f : band.fit) {
    z.push_back(f.z_sb), w.push_back(f.w_sb), sz.push_back(f.sigma_z_sb), sw.push_back(f.sigma_w_sb),
        rms.push_back(f.rms);
    n.push_back(std::int64_t(f.n));
  }
  group.set_attribute("model", "v(z) = 1/2 + 1/2 erf((z - z_sb) / w_sb), chapter eq. 13");
  group.write("r", band.r, units("m"));
  group.write("z_sb", z, units("m"));
  group.write("w_sb", w, units("m"));
  group.write("sigma_z_sb", sz, units("m"));
  group.write("sigma_w_sb", sw, units("m"));
  group.write("residual_rms", rms, units("1"));
  group.write("points", n);
}

void write_h5(const h5::Object& group, const DensityField& field) {
  const std::vector<hsize_t> dims{field.z.size(), field.r.size()};
  group.set_attribute("layout", "[z, r], averaged over phi");
  group.write("r", field.r, units("m"));
  group.write("z", field.z, units("m"));
  group.write<double>("number_density", field.number, dims, units("1/m^3"));
  group.write<double>("packing_fraction", field.packing, dims, units("1"));
}

void write_h5(const h5::Object& group, const LocalShearDeformation& d) {
  const std::vector<hsize_t> dims{d.z.size(), d.rings()};
  group.set_attribute("layout", "[slice, ring]; chapter eqs. 1-3");
  group.write_scalar("axis_x", d.axis_x, "m");
  group.write_scalar("axis_y", d.axis_y, "m");
  group.write("ring_edges", d.ring_edges, units("m"));
  group.write("ring_radius", d.ring_radius, units("m"));
  group.write("z", d.z, units("m"));
  group.write<double>("angle", d.angle, dims, units("rad"));
  group.write<double>("shift", d.shift, dims, units("m"));
  group.write<double>("correlation", d.correlation, dims, units("1"));
}

void write_h5(const h5::Object& group, const AxisFit& axis) {
  group.set_attribute("line", "x = x0 + tx z, y = y0 + ty z");
  group.write("z", axis.z, units("m"));
  group.write("x", axis.x, units("m"));
  group.write("y", axis.y, units("m"));
  group.write("weight", axis.weight, units("m^2"));
  group.write_scalar("x0", axis.x0, "m");
  group.write_scalar("y0", axis.y0, "m");
  group.write_scalar("tx", axis.tx, "1");
  group.write_scalar("ty", axis.ty, "1");
}

}  // namespace vmst::analysis
