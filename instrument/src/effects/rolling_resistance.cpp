// Rolling resistance of beads that are not quite spheres (non-sphericity, surface asperities): a
// constant rolling torque arm mu_r r_eff on top of the load-dependent sqrt(2 r_eff xi) of
// DESIGN.md section 3. Rolling is how a granular band dilates and widens; resisting it raises
// the shear strength and changes the band and the packing.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class RollingResistance final : public Effect {
 public:
  explicit RollingResistance(double arm) : arm_(arm) {}
  void sample_model(SampleModel& model) const override { model.rolling_friction += arm_; }

 private:
  double arm_;
};

constexpr EffectParameter kParameters[] = {
    {"arm", Dimension::dimensionless, 0.0, 0.5, 0.0, "constant rolling torque arm, in units of r_eff"},
};
constexpr Observable kMoves[] = {Observable::torque, Observable::band_width, Observable::density};

}  // namespace

extern const EffectType kRollingResistance = {
    "rolling_resistance", "the beads resist rolling (non-sphericity)", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<RollingResistance>(v[0]); },
    EffectStage::model, kMoves, true};

}  // namespace vmst::instrument::effects
