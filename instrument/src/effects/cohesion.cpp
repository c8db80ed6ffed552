// The cohesion level: the pull-off force F_adh of every bead-bead contact scaled (a powder more
// or less cohesive than its cohesion number says: humidity, surface state). Cohesive beds pour
// looser and are stronger.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class Cohesion final : public Effect {
 public:
  explicit Cohesion(double factor) : factor_(factor) {}
  void sample_model(SampleModel& model) const override { model.adhesion *= factor_; }

 private:
  double factor_;
};

constexpr EffectParameter kParameters[] = {
    {"factor", Dimension::dimensionless, 0.0, 10.0, 1.0, "adhesion force / the one of the cohesion number"},
};
constexpr Observable kMoves[] = {Observable::torque, Observable::density, Observable::axial_position,
                                 Observable::band_width};

}  // namespace

extern const EffectType kCohesion = {
    "cohesion", "the beads are more or less cohesive than the material says", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<Cohesion>(v[0]); },
    EffectStage::model, kMoves, true};

}  // namespace vmst::instrument::effects
