// The observables of the discrepancy workflow (issue 9, step 1): one vector per session, each
// value with its (group, step, position), computed by the same code for a measured and a
// simulated session. Plain data in: the sensor logs of the shear moves and, per tomogram, the
// volume, the particles segmented in it and their links from the previous tomogram (what
// `vmst analyze` computes). The caller (instrument/diagnose) reads a session into a SessionView.
//
// Groups (the names the effect library uses for what an effect moves):
//   torque, axial_position  per shear move, the mean reading in angle_bins equal parts of the
//                           move; position: the commanded angle at the bin's centre [rad]
//   band_height, band_width per linked tomogram, eq. 13 fitted per equal-area radial bin;
//                           position: the bin's centre radius [m]
//   axis_harmonic           per linked tomogram, the first azimuthal harmonic of the
//                           displacements as the axis it implies (fit_axis): offset x, y at the
//                           mid-height and the tilts times the bed height [m]; position 0..3
//   capillary_centre        per tomogram, the centre x, y of the capillary wall's outer edge (the
//                           first harmonic of its radius over azimuth) [m]; position 0, 1 (a group
//                           of its own: an effect that moves only the capillary shows in its chi^2)
//   density                 per tomogram, the packing fraction n(r, z) coarse-grained (w = 14.9 um)
//                           on a coarse grid [-]; position: z [m] (r runs fastest)
//   piston_rotation         per linked tomogram, the rotation of the lowest and the highest layer
//                           tenth of the particles tracked in the images (least squares of r dphi), of
//                           the lower piston's angle sensor (scaled to the commanded step by the
//                           upper sensor's reading, which is sampled at the same instants) and of the
//                           upper one over the moves [rad]; position 0..3
//   grey_profile            per tomogram, the mean grey value in radial rings over the middle of
//                           the bed, out to beyond the capillary wall [1/m]; position: r [m]
//   wall_profile            per tomogram, the mean grey value in wall_bins thin rings across the
//                           capillary wall over the middle of the bed [1/m]; position: r [m]
//   grey_noise              per tomogram, the noise of the grey values in an air ring outside the
//                           capillary, from differences between vertical neighbours [1/m];
//                           position 0
// The layout (keys) depends only on the session's protocol and these parameters, never on the
// data, so that measured and simulated vectors line up: a fit that does not converge gives
// the nearest admissible value, not a missing entry.
#pragma once

#include <string>
#include <vector>

#include "vmst/analysis/discrepancy.h"
#include "vmst/analysis/particles.h"
#include "vmst/analysis/track.h"
#include "vmst/analysis/volume.h"

namespace vmst::analysis {

struct Trace {
  std::vector<double> time, value;  // [s], SI
};

// One shear move of the upper piston, as its sensor logs show it.
struct ShearLog {
  int step = 0;                   // index of the move among the session's moves
  double from = 0, to = 0;        // commanded angles at its start and end [rad]
  Trace torque, axial_position;   // [N m], [m]
  Trace upper_angle, lower_angle; // [rad]
};

struct ScanView {
  int step = 0;                   // index of the tomogram among the session's tomograms
  double angle = 0;               // commanded upper-piston angle [rad]
  Volume tomogram;                // attenuation [1/m]
  ParticleTable particles;        // segmented in it
  bool has_links = false;         // linked from the previous tomogram
  Links links;                    // previous tomogram's rows -> rows of `particles`
  int shear_before = -1;          // index into SessionView::shears of the last move before it
};

struct SessionView {
  std::vector<ShearLog> shears;
  std::vector<ScanView> scans;
};

struct ObservableParams {
  double cell_radius = 0;        // inner radius of the capillary about the tomogram's axis [m]
  double particle_diameter = 0;  // nominal d [m]
  double z_low = 0, z_high = 0;  // the bed's height range the profiles cover [m]
  int angle_bins = 4;            // per shear move
  int band_bins = 2;             // radial bins of eq. 13
  int density_r = 3, density_z = 4;
  int grey_bins = 10;            // rings out to grey_extent x cell_radius
  double grey_extent = 1.2;
  int wall_bins = 20;             // rings across the capillary wall, from wall_from to
  double wall_from = 0.92, wall_to = 1.12;  // wall_to x cell_radius (the tiny preset's wall: 1 to 1.05)
  double noise_from = 1.08, noise_to = 1.16;  // the air ring of grey_noise, x cell_radius
  std::vector<std::string> validate() const;
};

Observables compute_observables(const SessionView& view, const ObservableParams& params);

}  // namespace vmst::analysis
