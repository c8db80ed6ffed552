// A tiny session made in a second, for the report tests: beads of 14 voxels in a cylinder,
// imaged as synthetic tomograms (analysis::synthetic) at 0, 1 and 2 deg of torsion through an
// erf band, with sensor logs, the ground truth and, for the first scan, a small radiograph stack.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include "vmst/analysis/synthetic.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::report::testing {

struct TinySession {
  double voxel = 2.2e-6;          // [m]
  double d = 14;                  // bead diameter [voxels]
  double radius = 36;             // cell radius [voxels]
  double height = 84;             // bed height [voxels]
  std::size_t nx = 78, nz = 92;   // tomogram [voxels]
  double z_sb = 42, w_sb = 20;    // band in bed voxels
  double step_deg = 1;            // two steps of this
  double centre_z = 3e-4;         // [m]
  bool with_projections = true;
};

inline analysis::ParticleTable to_metres(const std::vector<analysis::synthetic::Sphere>& s, const TinySession& t,
                                         double z_offset) {
  analysis::ParticleTable table;
  for (std::size_t i = 0; i < s.size(); ++i) {
    table.id.push_back(static_cast<std::int64_t>(i));
    table.x.push_back(s[i].x * t.voxel), table.y.push_back(s[i].y * t.voxel);
    table.z.push_back(t.centre_z + (s[i].z - z_offset) * t.voxel);
    table.radius.push_back(s[i].r * t.voxel);
    table.material.push_back(0);
  }
  return table;
}

// Writes the session into `dir` (removed first) and returns the true particles of the first scan.
inline void write_tiny_session(const std::string& dir, const TinySession& t = {}) {
  namespace syn = analysis::synthetic;
  std::filesystem::remove_all(dir);
  SessionMetadata meta;
  meta.name = "tiny";
  meta.protocol_file = "tiny.yaml";
  // A valid protocol: the analysis takes the beads' size distribution from it (the cell itself
  // is the scaled one of the parameters below).
  char protocol[512];
  std::snprintf(protocol, sizeof protocol,
                "name: tiny\nseed: 7\nsample:\n  material: glass_beads\n  size: {uniform: [%.6g um, %.6g um]}\n"
                "  cell_diameter: 2 mm\n  fill_height: 2 mm\nsteps:\n"
                "  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.5 kPa/s, tolerance: 0.05 kPa, settle: 5 s}\n"
                "  - scan\n",
                0.99e6 * t.d * t.voxel, 1e6 * t.d * t.voxel);
  meta.protocol_text = protocol;
  meta.protocol_expanded = "set_load\nscan\nshear\nscan\nshear\nscan\n";
  meta.preset = "test";
  meta.vmst_version = "test";
  meta.seed = 7;
  char p[512];
  std::snprintf(p, sizeof p,
                "cell.diameter = %.9g m\ntomogram.nx = %zu\ntomogram.nz = %zu\ntomogram.voxel_size = %.9g m\n"
                "tomogram.centre_z = %.9g m\ntomogram.particle_diameter = %.9g m\n",
                2 * t.radius * t.voxel, t.nx, t.nz, t.voxel, t.centre_z, t.d * t.voxel);
  meta.parameters = p;
  SessionWriter writer = SessionWriter::create(dir, meta);

  const std::vector<syn::Sphere> bed = syn::pack_cylinder(t.radius, t.height, t.d, 0.42, 11);
  const double z_offset = 0.5 * t.height;  // bed centred on the tomogram
  const double half = 0.5 * double(t.nx - 1);
  const std::array<std::size_t, 3> dims{t.nx, t.nx, t.nz};
  double clock = 0, angle = 0;
  auto sensors = [&](StepRecord& r, double duration) {
    for (int k = 0; k < kSensorCount; ++k)
      for (int i = 0; i <= 10; ++i) {
        const double time = clock + duration * i / 10;
        r.sensors[static_cast<std::size_t>(k)].time.push_back(time);
        r.sensors[static_cast<std::size_t>(k)].value.push_back(k == 3 ? angle : 1e-3 * (k + 1) * (1 + 0.1 * i));
      }
    r.instrument_start = clock, r.instrument_end = clock + duration;
    clock += duration;
  };
  std::int64_t index = 0;
  for (int scan = 0; scan < 3; ++scan) {
    if (scan == 0) {
      StepRecord load;
      load.index = index++, load.action = "set_load", load.stress_setpoint = 500;
      sensors(load, 60);
      writer.write_step(std::move(load), {});
    } else {
      StepRecord shear;
      shear.index = index++, shear.action = "shear";
      angle += t.step_deg * std::numbers::pi / 180;
      shear.angle = angle;
      sensors(shear, 10);
      writer.write_step(std::move(shear), {});
    }
    syn::Torsion torsion;
    torsion.dtheta = angle, torsion.z_sb = t.z_sb, torsion.w_sb = t.w_sb;
    std::vector<syn::Sphere> now = bed, in_voxels = bed;
    for (std::size_t i = 0; i < bed.size(); ++i) {
      const auto q = torsion.apply(bed[i].x, bed[i].y, bed[i].z);
      now[i].x = q[0], now[i].y = q[1], now[i].z = q[2];
      in_voxels[i] = now[i];
      in_voxels[i].x += half, in_voxels[i].y += half;
      in_voxels[i].z += 0.5 * double(t.nz - 1) - z_offset;
    }
    syn::Imaging imaging;
    imaging.background = 0;  // air, as in a session's tomograms (attenuation units)
    imaging.seed = 100 + scan;
    const analysis::Volume v = syn::render(in_voxels, dims, t.voxel, imaging);
    StepRecord record;
    record.index = index++, record.action = "scan", record.angle = angle;
    sensors(record, 600);
    Volume tomogram;
    tomogram.dims = {t.nz, t.nx, t.nx};
    tomogram.voxel_size = t.voxel;
    tomogram.data = v.data;
    record.tomogram = std::move(tomogram);
    if (t.with_projections && scan == 0) {
      // One projection along y (the sum of each column of voxels), a flat and a dark frame.
      ProjectionStack stack;
      stack.dims = {3, t.nz, t.nx};
      stack.pixel_size = t.voxel;
      stack.rotation_angle = {0, 0, 0};
      stack.image_key = {0, 1, 2};
      stack.data.assign(3 * t.nz * t.nx, 0.0f);
      for (std::size_t k = 0; k < t.nz; ++k)
        for (std::size_t i = 0; i < t.nx; ++i) {
          double sum = 0;
          for (std::size_t j = 0; j < t.nx; ++j) sum += v.at(i, j, k);
          const std::size_t row = t.nz - 1 - k;  // row 0 at the top
          stack.data[row * t.nx + i] = float(1000 * std::exp(-0.02 * sum) + 10);
          stack.data[t.nz * t.nx + row * t.nx + i] = 1010;
          stack.data[2 * t.nz * t.nx + row * t.nx + i] = 10;
        }
      record.projections = std::move(stack);
    }
    StepTruth truth;
    truth.particles = to_metres(now, t, z_offset);
    writer.write_step(std::move(record), truth);
  }
}

}  // namespace vmst::instrument::report::testing
