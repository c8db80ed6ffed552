// `vmst analyze SESSION [--truth] [--json]`: segments every tomogram of a session, tracks the
// particles from scan to scan (plain nearest-assignment for small steps, the 2D local shear
// deformation as the prior for large ones), fits the shear band and the density field, and
// writes figures (PNG) and tables (CSV, HDF5) into SESSION/analysis. With --truth it reads the
// ground truth as well and prints the round-trip scores.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>

#include "json.h"
#include "subcommands.h"
#include "vmst/analysis/density.h"
#include "vmst/analysis/figures.h"
#include "vmst/analysis/io.h"
#include "vmst/analysis/kinematics.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/shear.h"
#include "vmst/analysis/track.h"
#include "vmst/analysis/truth.h"
#include "vmst/core/h5.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/join/round_trip.h"
#include "vmst/instrument/session.h"

namespace vmst::cli {

int run_analyze(std::span<const std::string> args) {
  Options options("analyze", "Segments, tracks and fits the tomograms of a session; --truth scores them.", args);
  const bool truth = options.flag("truth", "compare with the ground truth and print the round-trip scores");
  const bool as_json = options.flag("json", "print the scores as JSON");
  const auto files = options.positionals("SESSION", 1, 1);
  if (!options.finish()) return 0;
  const instrument::join::RoundTrip result = instrument::join::analyze_session(files[0], truth);
  const std::string out = result.output_directory;
  if (as_json) {
    JsonWriter json;
    json.begin_object().field("session", files[0]).field("output", out);
    json.key("steps").begin_array();
    for (const auto& s : result.steps) {
      json.begin_object().field("step", s.step).field("angle_deg", s.angle / analysis::kDegree);
      json.field("found", static_cast<std::int64_t>(s.found));
      if (truth) {
        json.field("recall", s.detection.recall).field("precision", s.detection.precision);
        json.field("rms_x_vox", s.rms_voxels[0]).field("rms_y_vox", s.rms_voxels[1]).field("rms_z_vox", s.rms_voxels[2]);
        if (s.has_link)
          json.field("step_deg", s.step_angle / analysis::kDegree)
              .field("link_efficiency", s.links.efficiency)
              .field("link_purity", s.links.purity);
      }
      json.end_object();
    }
    json.end_array();
    json.field("z_sb_m", result.band.z_sb).field("w_sb_m", result.band.w_sb);
    if (truth) json.field("true_z_sb_m", result.true_band.z_sb).field("true_w_sb_m", result.true_band.w_sb);
    json.end_object();
    std::printf("%s\n", json.str().c_str());
    return 0;
  }
  std::printf("analysis   %s\n\n", out.c_str());
  std::printf("%5s %9s %9s %7s", "step", "angle/deg", "found", "d_step");
  if (truth) std::printf(" %8s %9s %7s %7s %7s %9s %8s", "recall", "precision", "rms_x", "rms_y", "rms_z", "link_eff", "purity");
  std::printf("\n");
  for (const auto& s : result.steps) {
    std::printf("%5lld %9.3f %9zu %7.2f", static_cast<long long>(s.step), s.angle / analysis::kDegree, s.found,
                s.step_angle / analysis::kDegree);
    if (truth) {
      std::printf(" %7.3f%% %8.3f%% %7.3f %7.3f %7.3f", 100 * s.detection.recall, 100 * s.detection.precision,
                  s.rms_voxels[0], s.rms_voxels[1], s.rms_voxels[2]);
      if (s.has_link) std::printf(" %8.3f%% %7.3f%%", 100 * s.links.efficiency, 100 * s.links.purity);
    }
    std::printf("\n");
  }
  std::printf("\nshear band (all steps, tomograms): z_sb %.1f um, w_sb %.1f um\n", result.band.z_sb * 1e6,
              result.band.w_sb * 1e6);
  if (truth)
    std::printf("shear band (true trajectories):    z_sb %.1f um, w_sb %.1f um\n", result.true_band.z_sb * 1e6,
                result.true_band.w_sb * 1e6);
  return 0;
}

}  // namespace vmst::cli
