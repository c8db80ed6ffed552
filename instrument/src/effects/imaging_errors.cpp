// The one place where imaging effects reach the virtual CT: the acquisition differs from the
// scan the reconstruction assumes by the errors, nothing else.
#include <cmath>

#include "vmst/instrument/effects.h"
#include "vmst/xray/acquire.h"

namespace vmst::instrument {

xray::CtParams with_imaging_errors(const xray::CtParams& nominal, const ImagingErrors& errors) {
  xray::CtParams acquired = nominal;
  if (errors.spectral_variance > 0) {
    acquired.beam.spectral = xray::Spectral::polychromatic;
    acquired.beam.spectrum.variance_fraction = errors.spectral_variance;
    acquired.beam.spectrum.centre_keV = nominal.beam.effective_energy_keV;
  }
  // A centre of rotation the reconstruction does not know: the acquisition's axis moves alone.
  acquired.scan.axis_offset += errors.axis_offset;
  if (errors.blur > 0) {
    xray::BlurParams& blur = acquired.detector.blur;
    const double extra = errors.blur / nominal.scan.object_pixel_size();  // [binned pixels]
    blur.sigma = blur.enabled ? std::hypot(blur.sigma, extra) : extra;
    blur.enabled = true;
  }
  return acquired;
}

}  // namespace vmst::instrument
