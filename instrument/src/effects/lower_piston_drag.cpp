// The lower piston is dragged along by a fraction of each step of the upper piston (DESIGN.md
// section 4: 0.19 deg mean error per step at the lower piston on the real device).
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class LowerPistonDrag final : public Effect {
 public:
  explicit LowerPistonDrag(double fraction) : fraction_(fraction) {}
  void shear_increment(ShearIncrement& increment) const override {
    increment.lower += fraction_ * increment.upper;
  }

 private:
  double fraction_;
};

constexpr EffectParameter kParameters[] = {
    {"fraction", Dimension::dimensionless, 0.0, 1.0, 0.0,
     "share of each upper-piston step the lower piston follows"},
};
// The lower piston turning with the sample moves the band up, off the lower piston, and takes
// torque off it; the images show the lower piston turning.
constexpr Observable kMoves[] = {Observable::piston_rotation, Observable::band_height, Observable::torque};

}  // namespace

extern const EffectType kLowerPistonDrag = {"lower_piston_drag",
                                            "the lower piston follows a fraction of each step", kParameters,
                                            [](std::span<const double> v) -> std::unique_ptr<Effect> {
                                              return std::make_unique<LowerPistonDrag>(v[0]);
                                            },
                                            EffectStage::instrument, kMoves, true};

}  // namespace vmst::instrument::effects
