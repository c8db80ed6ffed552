// Scores against ground truth (the true particle table per step, handed over as plain data).
// Detections and truth are matched 1:1 within a gate by the same exact assignment the tracker
// uses (minimal sum of squared distances). Link efficiency is always reported with purity.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/analysis/track.h"

namespace vmst::analysis {

struct DetectionScore {
  std::size_t truth = 0, found = 0, matched = 0;
  double recall = 0.0, precision = 0.0;
  std::array<double, 3> rms{}, bias{};  // per-axis centre error found - true [m]
  double diameter_bias = 0.0;           // mean (d_found - d_true) [m]
  double volume_bias = 0.0;             // mean (V_found / V_true - 1) [-]
  std::vector<std::int64_t> truth_id;   // per found row: id of the matched true particle, or -1
};

DetectionScore score_detection(const ParticleTable& truth, const ParticleTable& found, double gate);

struct LinkScore {
  std::size_t rows = 0, links = 0, correct = 0, linkable = 0, correct_linkable = 0;
  double efficiency = 0.0;           // links / rows
  double purity = 0.0;               // links joining the same true particle / links
  double correct_of_linkable = 0.0;  // correct links / rows whose true particle is found in b
};

// true_a / true_b: true id of each row of frame a / b (-1: unmatched detection).
LinkScore score_links(const Links& links, std::span<const std::int64_t> true_a,
                      std::span<const std::int64_t> true_b);

// Times a track's true identity changes between consecutive frames (rows with a true id).
std::size_t id_switches(const Tracks& tracks, std::span<const std::vector<std::int64_t>> true_ids);

}  // namespace vmst::analysis
