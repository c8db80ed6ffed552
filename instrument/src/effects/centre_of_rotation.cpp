// A centre-of-rotation offset: the stage's axis is not where the reconstruction puts it (the
// detector centre). Over 360 deg, opposite views shift the object the opposite ways: every point
// is smeared alike wherever it lies (transfer function cos(2 pi k offset)), edges doubled at
// +- the offset, beads blurred; the projections' noise is only moved (unlike a detector blur's).
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class CentreOfRotation final : public Effect {
 public:
  explicit CentreOfRotation(double offset) : offset_(offset) {}
  void imaging(ImagingErrors& errors) const override { errors.axis_offset += offset_; }

 private:
  double offset_;
};

constexpr EffectParameter kParameters[] = {
    {"offset", Dimension::length, -50e-6, 50e-6, 0.0, "axis offset along the detector rows, at the sample"},
};
constexpr Observable kMoves[] = {Observable::grey_profile, Observable::wall_profile};

}  // namespace

extern const EffectType kCentreOfRotation = {
    "centre_of_rotation", "the scans' rotation centre is off the reconstruction's", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<CentreOfRotation>(v[0]); },
    EffectStage::imaging, kMoves, true};

}  // namespace vmst::instrument::effects
