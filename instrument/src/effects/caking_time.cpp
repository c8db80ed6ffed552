// Time-dependent adhesion on another time scale: the caking time t_c of the age-dependent
// adhesion (chapter eqs. 6-7, KCl's model 3) scaled. Contacts that cake faster make the powder
// stronger after every rest (scan, hold). Glass beads' law (model 1) has no age dependence, so
// there it is the identity.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class CakingTime final : public Effect {
 public:
  explicit CakingTime(double scale) : scale_(scale) {}
  void sample_model(SampleModel& model) const override { model.caking_time *= scale_; }

 private:
  double scale_;
};

constexpr EffectParameter kParameters[] = {
    {"scale", Dimension::dimensionless, 0.05, 20.0, 1.0, "caking time t_c / the material's"},
};
constexpr Observable kMoves[] = {Observable::torque, Observable::band_width, Observable::axial_position};

}  // namespace

extern const EffectType kCakingTime = {
    "caking_time", "contacts cake on another time scale t_c (age-dependent adhesion; KCl)", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<CakingTime>(v[0]); },
    EffectStage::model, kMoves, true};

}  // namespace vmst::instrument::effects
