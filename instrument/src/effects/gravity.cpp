// Gravity scaled: the weight of the beads against their adhesion (the Bond number), which sets
// how densely the poured bed settles and so how high it stands. It acts through the pour (whose
// raised gravity scales with it) and the bed's own weight afterwards; a checkpoint restores
// gravity, so only a run prepared with it shows it.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class Gravity final : public Effect {
 public:
  explicit Gravity(double factor) : factor_(factor) {}
  void sample_model(SampleModel& model) const override { model.gravity *= factor_; }

 private:
  double factor_;
};

constexpr EffectParameter kParameters[] = {
    {"factor", Dimension::dimensionless, 0.25, 4.0, 1.0, "gravity / 9.81 m/s^2"},
};
constexpr Observable kMoves[] = {Observable::density, Observable::axial_position};

}  // namespace

extern const EffectType kGravity = {
    "gravity", "the beads weigh more or less against their adhesion", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<Gravity>(v[0]); },
    EffectStage::preparation, kMoves, true};

}  // namespace vmst::instrument::effects
