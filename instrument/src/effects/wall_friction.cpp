// Wall friction different from particle friction: the glass capillary and the PEEK pistons are
// not as rough as the beads are among themselves. The torque is carried partly by the wall
// turning with the upper piston, and the band bends where it meets the wall.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class WallFriction final : public Effect {
 public:
  explicit WallFriction(double ratio) : ratio_(ratio) {}
  void sample_model(SampleModel& model) const override { model.wall_friction = ratio_ * model.friction; }

 private:
  double ratio_;
};

constexpr EffectParameter kParameters[] = {
    {"ratio", Dimension::dimensionless, 0.0, 4.0, 1.0,
     "sliding coefficient against the walls / that between the beads"},
};
constexpr Observable kMoves[] = {Observable::torque, Observable::band_height, Observable::band_width};

}  // namespace

extern const EffectType kWallFriction = {
    "wall_friction", "the walls' sliding coefficient differs from the beads' own", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<WallFriction>(v[0]); },
    EffectStage::model, kMoves, true};

}  // namespace vmst::instrument::effects
