// A preparation density gradient: a graded pour in which the beads that form the bottom of the
// bed arrive faster (the sieve shaken harder at the start), so the bottom packs denser, as the
// real device's beds are (DESIGN.md section 4). The extra speed falls linearly from
// `bottom_speed` for the lowest beads of the pour column to none at its top.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class DensityGradient final : public Effect {
 public:
  explicit DensityGradient(double speed) : speed_(speed) {}
  void sample_model(SampleModel& model) const override { model.pour_gradient += speed_; }

 private:
  double speed_;
};

constexpr EffectParameter kParameters[] = {
    {"bottom_speed", Dimension::velocity, 0.0, 2.0, 0.0,
     "extra speed of the lowest beads leaving the sieve (none at the top)"},
};
constexpr Observable kMoves[] = {Observable::density, Observable::band_height, Observable::axial_position};

}  // namespace

extern const EffectType kDensityGradient = {
    "density_gradient", "the poured bed is denser at the bottom (graded pour)", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<DensityGradient>(v[0]); },
    EffectStage::preparation, kMoves, true};

}  // namespace vmst::instrument::effects
