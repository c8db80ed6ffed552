// The segmentation of one scan step: the upper piston's face from the axial position sensor and
// the vanes' angles from the piston angle sensors, read as the scan starts.
#include <gtest/gtest.h>

#include <cmath>

#include "vmst/instrument/join/round_trip.h"

namespace vmst::instrument::join {
namespace {

SensorSeries series(double start, double first_second, double later) {
  SensorSeries s;
  for (int i = 0; i < 30; ++i) {
    s.time.push_back(start + 0.1 * i);
    // Alternating readings about the value of the first second; then the piston creeps.
    s.value.push_back(0.1 * i <= 1.0 + 1e-9 ? first_second + (i % 2 ? 1e-3 : -1e-3) * first_second : later);
  }
  return s;
}

TEST(StepSegmentParams, UpperFaceAndVaneAnglesFromTheSensorsAtTheScanStart) {
  SessionImaging imaging;
  imaging.segment.sample_z_min = 40e-6;
  imaging.segment.vane_count = 4;
  imaging.segment.vane_height = 60e-6, imaging.segment.vane_thickness = 40e-6;
  StepRecord record;
  record.sensors[static_cast<int>(SensorId::axial_position)] = series(500.0, 1.9e-3, 1.8e-3);
  record.sensors[static_cast<int>(SensorId::upper_angle)] = series(500.0, 0.2, 0.25);
  record.sensors[static_cast<int>(SensorId::lower_angle)] = series(500.0, 0.01, 0.02);
  const analysis::SegmentParams p = step_segment_params(imaging, record);
  // 11 readings in the first second (0 .. 1.0 s): 6 low, 5 high by 0.1 %.
  const double skew = (5.0 - 6.0) / 11.0 * 1e-3;
  EXPECT_NEAR(p.sample_z_max, 40e-6 + 1.9e-3 * (1 + skew), 1e-12);
  EXPECT_NEAR(p.upper_vane_angle, 0.2 * (1 + skew), 1e-12);
  EXPECT_NEAR(p.lower_vane_angle, 0.01 * (1 + skew), 1e-12);
  EXPECT_EQ(p.vane_count, 4);
  EXPECT_TRUE(p.validate().empty());
}

TEST(StepSegmentParams, WithoutReadingsTheUpperFaceStaysOpen) {
  SessionImaging imaging;
  imaging.segment.sample_z_min = 40e-6;
  const analysis::SegmentParams p = step_segment_params(imaging, StepRecord{});
  EXPECT_TRUE(std::isinf(p.sample_z_max));
  EXPECT_EQ(p.upper_vane_angle, 0.0);
}

}  // namespace
}  // namespace vmst::instrument::join
