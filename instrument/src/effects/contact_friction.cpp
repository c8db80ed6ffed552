// The beads' own sliding coefficient, scaled: not a missing effect but the base model's parameter
// the discrepancy workflow refits together with the effect it adds (issue 9, step 6). The
// protocol's mu is a plane-shear calibration with an uncertainty of its own; the walls' follow it
// (how they differ from the beads is wall_friction, applied after this in registry order).
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class ContactFriction final : public Effect {
 public:
  explicit ContactFriction(double ratio) : ratio_(ratio) {}
  void sample_model(SampleModel& model) const override {
    model.friction *= ratio_;
    model.wall_friction *= ratio_;
  }

 private:
  double ratio_;
};

constexpr EffectParameter kParameters[] = {
    {"ratio", Dimension::dimensionless, 0.25, 2.0, 1.0, "sliding coefficient between the beads / the protocol's"},
};
constexpr Observable kMoves[] = {Observable::torque, Observable::axial_position, Observable::band_height,
                                 Observable::band_width};

}  // namespace

extern const EffectType kContactFriction = {
    "contact_friction", "the beads' sliding coefficient differs from the protocol's (a base parameter, refitted)",
    kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<ContactFriction>(v[0]); },
    EffectStage::model, kMoves, false};

}  // namespace vmst::instrument::effects
