// Beam hardening: the lab tube's polychromatic beam instead of the monochromatic model at the
// effective energy. The low energies are absorbed first, so thick paths look less attenuating
// than thin ones: grey values cup across the cell and streak between beads. The strength is the
// fraction of the tube's energy variance kept about the effective energy: 0 is the model itself,
// and to leading order the grey-value errors grow in proportion to it, so a fit can leave the off
// value (a tube voltage cannot: the monochromatic model is no voltage's limit).
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class BeamHardening final : public Effect {
 public:
  explicit BeamHardening(double variance) : variance_(variance) {}
  void imaging(ImagingErrors& errors) const override { errors.spectral_variance = variance_; }

 private:
  double variance_;
};

constexpr EffectParameter kParameters[] = {
    {"spectral_variance", Dimension::dimensionless, 0.0, 1.0, 0.0,
     "fraction of the 50 kV tungsten tube's energy variance (1: the chapter's CT spectrum)"},
};
constexpr Observable kMoves[] = {Observable::grey_profile, Observable::wall_profile};

}  // namespace

extern const EffectType kBeamHardening = {
    "beam_hardening", "the scans see a polychromatic tube spectrum (beam hardening)", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<BeamHardening>(v[0]); },
    EffectStage::imaging, kMoves, true};

}  // namespace vmst::instrument::effects
