// Tomogram to particles (chapter 2.2, DESIGN.md section 6): binarize, markers from the FFT
// correlation with an idealized particle, marker-based 3D watershed on the distance map, then
// per-particle grey-weighted centre, volume, equivalent diameter, sphericity, bounding box.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/analysis/volume.h"

namespace vmst::analysis {

struct SegmentParams {
  double particle_diameter = 30e-6;     // nominal d: the size filter [m]
  // Diameter of the idealized particle mask the markers are correlated with [m]; NaN: the
  // nominal d. Give the smallest diameter expected: a mask wider than a particle takes in the
  // flank of a larger neighbour, which then swallows the small particle's peak (they merge).
  double mask_diameter = std::numeric_limits<double>::quiet_NaN();
  // The container (capillary) as a vertical cylinder of this inner radius about (x, y) [m];
  // voxels outside it are not sample: they count as background everywhere (levels, binary,
  // correlation, grey centres), so a wall the particles touch neither merges with them nor
  // biases the grey levels. 0: no container, the whole volume is sample.
  double container_radius = 0.0;
  double container_x = 0.0, container_y = 0.0;
  // The pistons' faces [m]: voxels whose centres lie below sample_z_min or above sample_z_max
  // are not sample and are set aside as outside the container is. A piston fainter than the
  // beads is background in the binary, but its grey is not the pores': in the grey tail and the
  // blur below a bead resting on it, it sank the bead's grey-weighted centre (test: -0.1 to
  // -0.3 voxel). Infinite: no piston in view.
  double sample_z_min = -std::numeric_limits<double>::infinity();
  double sample_z_max = std::numeric_limits<double>::infinity();
  // Radial vanes on each finite piston face (the DEM cell's vane outline): vane_count prisms
  // about the container's axis (container_x, container_y), standing vane_height into the sample;
  // in a vane's frame (r along it from the axis, t across) vane_inner_radius <= r <=
  // vane_tip_radius (clipped to the container's wall; unbounded without a container),
  // |t| <= vane_thickness / 2, the half width narrowing linearly to zero over the last
  // vane_point_length before the tip (0: a flat tip face). The first vane at lower_vane_angle
  // (upper_vane_angle) from +x about the axis, the others evenly spaced. Voxels whose centres lie
  // on a vane are set aside as the pistons are, so a vane is never a particle and its grey never
  // weighs in a bead's centre. vane_count 0: flat pistons. The defaults of the radii are plates
  // from the axis to the wall.
  int vane_count = 0;
  double vane_height = 0, vane_thickness = 0;         // [m]
  double vane_inner_radius = 0;                       // [m]
  double vane_tip_radius = std::numeric_limits<double>::infinity();  // [m]
  double vane_point_length = 0;                       // [m]
  double lower_vane_angle = 0, upper_vane_angle = 0;  // [rad]
  double psf_sigma = 2.2e-6;            // Gaussian blur of the imaging system [m]
  double smoothing_sigma_voxels = 1.0;  // extra denoising blur before binarizing [voxels]
  double marker_min_distance = 0.43;    // markers closer than this (x mask diameter) are suppressed [-]
  double marker_fraction = 0.5;         // marker threshold: this fraction of the ideal peak contrast [-]
  double min_diameter = 0.5;            // size filter: keep d_eq in [min, max] x d [-]
  double max_diameter = 2.0;
  int band_voxels = 3;       // grey tail integrated around each particle [voxels]
  bool fill_holes = true;    // hollow particles become one solid label
  bool keep_labels = false;  // return the label volume (4 bytes per voxel)
  // Grey levels of background and particle; NaN: estimated from the image histogram, then
  // refined from voxels far from and deep inside the particles. The background may be given
  // alone (a tomogram in attenuation units has air at 0, whatever else is in view).
  double background = std::numeric_limits<double>::quiet_NaN();
  double foreground = std::numeric_limits<double>::quiet_NaN();

  std::vector<std::string> validate() const;
};

// One row per kept particle, parallel arrays. particles.id is the watershed label.
struct Segmentation {
  ParticleTable particles;                // centre [m]; radius = d_eq / 2 [m]
  std::vector<double> volume;             // envelope volume from partial volume [m^3]
  std::vector<std::int64_t> voxel_count;  // binary voxels of the label
  // Sphericity psi = pi^(1/3) (6 V)^(2/3) / A with V the voxel count and A the Cauchy-Crofton
  // area from the three axis projections, A = (2/3) * (exposed voxel faces): exact in the mean
  // for convex bodies, so ~1 for digital balls instead of the ~0.67 of raw face counting.
  std::vector<double> sphericity;
  std::vector<std::array<std::int32_t, 6>> bounding_box;  // i0, j0, k0, i1, j1, k1 (inclusive)
  std::vector<std::int32_t> labels;                       // only with keep_labels; 0 = background or removed

  double background = 0.0, foreground = 0.0;  // grey levels used
  double threshold = 0.0;                     // binarization level (on the smoothed image)
  double marker_threshold = 0.0;              // minimum correlation of a marker
  std::size_t markers = 0;                    // watershed seeds (incl. marker-less components)
  std::size_t removed_small = 0, removed_large = 0;
  double removed_volume_fraction = 0.0;  // removed / all segmented volume
  // CPU time of each stage, all threads together, in pipeline order: where the time goes, for
  // the benchmarks (the machine is shared, so wall time says little).
  struct Stage {
    const char* name;
    double cpu_seconds;
  };
  std::vector<Stage> stages;
};

// Ideal profile: grey fraction at distance r from the centre of a ball of radius R blurred by
// an isotropic Gaussian of standard deviation sigma (all in the same length unit).
double blurred_ball_profile(double r, double radius, double sigma);

Segmentation segment(const Volume& volume, const SegmentParams& params);

}  // namespace vmst::analysis
