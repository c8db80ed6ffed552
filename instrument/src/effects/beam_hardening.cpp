// Beam hardening: the lab tube's polychromatic beam instead of the monochromatic model at the
// effective energy. The low energies are absorbed first, so thick paths look less attenuating
// than thin ones: grey values cup across the cell and streak between beads.
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class BeamHardening final : public Effect {
 public:
  explicit BeamHardening(double voltage) : voltage_(voltage) {}
  void imaging(ImagingErrors& errors) const override { errors.tube_voltage = voltage_; }

 private:
  double voltage_;
};

constexpr EffectParameter kParameters[] = {
    {"tube_voltage", Dimension::voltage, 0.0, 150e3, 0.0,
     "voltage of the tungsten tube (from 10 kV; 50 kV on the chapter's CT)"},
};
constexpr Observable kMoves[] = {Observable::grey_profile, Observable::wall_profile};

}  // namespace

extern const EffectType kBeamHardening = {
    "beam_hardening", "the scans see a polychromatic tube spectrum (beam hardening)", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<BeamHardening>(v[0]); },
    EffectStage::imaging, kMoves, true};

}  // namespace vmst::instrument::effects
