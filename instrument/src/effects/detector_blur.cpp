// Detector blur beyond the nominal PSF (scintillator thickness, optics out of focus): a Gaussian
// of sigma at the sample added in quadrature. Edges soften, small beads lose contrast.
#include <cmath>

#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

class DetectorBlur final : public Effect {
 public:
  explicit DetectorBlur(double sigma) : sigma_(sigma) {}
  void imaging(ImagingErrors& errors) const override { errors.blur = std::hypot(errors.blur, sigma_); }

 private:
  double sigma_;
};

constexpr EffectParameter kParameters[] = {
    {"sigma", Dimension::length, 0.0, 20e-6, 0.0, "extra PSF standard deviation, at the sample"},
};
constexpr Observable kMoves[] = {Observable::grey_profile, Observable::wall_profile, Observable::grey_noise};

}  // namespace

extern const EffectType kDetectorBlur = {
    "detector_blur", "the detector blurs more than its nominal PSF", kParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> { return std::make_unique<DetectorBlur>(v[0]); },
    EffectStage::imaging, kMoves, true};

}  // namespace vmst::instrument::effects
