// The rotation axis is off the capillary axis and tilted (DESIGN.md section 4): the upper piston
// and the capillary turn about it in the DEM (DemCell::set_angular_velocities), so the bed above
// the band turns about it too and the capillary moves by the offset times the angle. The CT's
// own axis stays on the cell axis.
#include <numbers>

#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class RotationAxisMisalignment final : public Effect {
 public:
  explicit RotationAxisMisalignment(std::span<const double> v)
      : offset_x_(v[0]), offset_y_(v[1]), tilt_(v[2]), azimuth_(v[3]) {}
  void rotation_axis(RotationAxis& axis) const override {
    axis.offset_x += offset_x_;
    axis.offset_y += offset_y_;
    axis.tilt = tilt_;
    axis.tilt_azimuth = azimuth_;
  }

 private:
  double offset_x_, offset_y_, tilt_, azimuth_;
};

constexpr double kDeg = std::numbers::pi / 180;
constexpr EffectParameter kParameters[] = {
    {"offset_x", Dimension::length, -200e-6, 200e-6, 0.0, "axis offset from the capillary axis, x"},
    {"offset_y", Dimension::length, -200e-6, 200e-6, 0.0, "axis offset from the capillary axis, y"},
    {"tilt", Dimension::angle, 0.0, 5 * kDeg, 0.0, "tilt of the axis against the capillary axis"},
    {"tilt_azimuth", Dimension::angle, -360 * kDeg, 360 * kDeg, 0.0, "direction the axis leans towards"},
};
constexpr Observable kMoves[] = {Observable::axis_harmonic, Observable::capillary_centre};

}  // namespace

extern const EffectType kRotationAxisMisalignment = {
    "rotation_axis_misalignment", "the rotation axis is offset from and tilted against the capillary axis",
    kParameters, [](std::span<const double> v) -> std::unique_ptr<Effect> {
      return std::make_unique<RotationAxisMisalignment>(v);
    },
    EffectStage::instrument, kMoves, true};

}  // namespace vmst::instrument::effects
