// The effect library of the discrepancy workflow: every effect declares where it acts and what
// it moves, is the identity at its off values on every hook, and changes the DEM model or the
// acquisition as its parameters say (by hand).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "vmst/instrument/effects.h"
#include "vmst/xray/acquire.h"

namespace vmst::instrument {
namespace {

SampleModel some_model() {
  SampleModel m;
  m.friction = 0.4, m.wall_friction = 0.4, m.rolling_friction = 0, m.adhesion = 9e-8, m.caking_time = 900;
  return m;
}

bool same(const SampleModel& a, const SampleModel& b) {
  return a.friction == b.friction && a.wall_friction == b.wall_friction && a.rolling_friction == b.rolling_friction &&
         a.adhesion == b.adhesion && a.caking_time == b.caking_time && a.gravity == b.gravity &&
         a.pour_gradient == b.pour_gradient;
}

TEST(EffectLibrary, EveryEffectDeclaresItsStageAndObservablesAndTheLibraryHoldsIssueNinesEffects) {
  std::set<std::string> names;
  for (int i = 0; i < kObservableCount; ++i) names.insert(std::string(observable_name(static_cast<Observable>(i))));
  EXPECT_EQ(names, (std::set<std::string>{"torque", "axial_position", "band_height", "band_width", "axis_harmonic", "capillary_centre",
                                          "density", "piston_rotation", "grey_profile", "wall_profile",
                                          "grey_noise"}));
  std::set<std::string> candidates;
  for (const EffectType& type : effect_types()) {
    EXPECT_FALSE(type.moves.empty()) << type.name;
    EXPECT_FALSE(type.parameters.empty()) << type.name;
    if (type.is_candidate) candidates.insert(std::string(type.name));
  }
  EXPECT_EQ(candidates, (std::set<std::string>{"lower_piston_drag", "rotation_axis_misalignment", "wall_friction",
                                               "rolling_resistance", "caking_time", "density_gradient", "cohesion",
                                               "gravity", "beam_hardening", "centre_of_rotation", "detector_blur"}));
  // Sensor drift is the out-of-library effect of the workflow's tests.
  EXPECT_FALSE(find_effect_type("force_sensor_drift")->is_candidate);
  EXPECT_FALSE(find_effect_type("torque_sensor_drift")->is_candidate);
  EXPECT_EQ(find_effect_type("gravity")->stage, EffectStage::preparation);
  EXPECT_EQ(find_effect_type("density_gradient")->stage, EffectStage::preparation);
  EXPECT_EQ(find_effect_type("wall_friction")->stage, EffectStage::model);
  EXPECT_EQ(find_effect_type("detector_blur")->stage, EffectStage::imaging);
}

TEST(EffectLibrary, EachEffectMadeAtItsOffValuesIsTheIdentityOnTheModelAndImagingHooks) {
  // Made directly (an EffectSet drops all-off settings before they act, which would prove nothing).
  for (const EffectType& type : effect_types()) {
    std::vector<double> off;
    for (const EffectParameter& p : type.parameters) off.push_back(p.off);
    const auto effect = type.make(off);
    SampleModel model = some_model();
    effect->sample_model(model);
    EXPECT_TRUE(same(model, some_model())) << type.name;
    ImagingErrors errors;
    effect->imaging(errors);
    EXPECT_EQ(errors.spectral_variance, 0.0) << type.name;
    EXPECT_EQ(errors.axis_offset, 0.0) << type.name;
    EXPECT_EQ(errors.blur, 0.0) << type.name;
  }
}

TEST(EffectLibrary, ModelEffectsChangeTheSampleModelAsTheirParametersSay) {
  const std::vector<EffectSetting> settings = {{"wall_friction", {0.25}}, {"rolling_resistance", {0.1}},
                                               {"caking_time", {2}},      {"cohesion", {3}},
                                               {"gravity", {0.5}},        {"density_gradient", {4}}};
  const EffectSet set(settings);
  const SampleModel m = set.sample_model(some_model());
  EXPECT_DOUBLE_EQ(m.friction, 0.4);
  EXPECT_DOUBLE_EQ(m.wall_friction, 0.1);
  EXPECT_DOUBLE_EQ(m.rolling_friction, 0.1);
  EXPECT_DOUBLE_EQ(m.caking_time, 1800);
  EXPECT_DOUBLE_EQ(m.adhesion, 2.7e-7);
  EXPECT_DOUBLE_EQ(m.gravity, 0.5 * 9.81);
  EXPECT_DOUBLE_EQ(m.pour_gradient, 4);
  // Imaging and instrument hooks stay nominal.
  EXPECT_EQ(set.imaging_errors().blur, 0.0);
  EXPECT_EQ(set.shear_increment(0.01).lower, 0.0);
}

// The base model's friction, refitted with a winner: scales the beads' and the walls' sliding
// coefficients alike, and a wall friction then acts relative to the scaled one.
TEST(EffectLibrary, TheContactFrictionScalesBothCoefficientsBeforeAWallFrictionActs) {
  const EffectType* type = find_effect_type("contact_friction");
  ASSERT_NE(type, nullptr);
  EXPECT_FALSE(type->is_candidate);
  EXPECT_EQ(type->stage, EffectStage::model);
  const SampleModel scaled = EffectSet(std::vector<EffectSetting>{{"contact_friction", {1.5}}}).sample_model(some_model());
  EXPECT_DOUBLE_EQ(scaled.friction, 0.6);
  EXPECT_DOUBLE_EQ(scaled.wall_friction, 0.6);
  const SampleModel both =
      EffectSet(std::vector<EffectSetting>{{"wall_friction", {0.25}}, {"contact_friction", {1.5}}}).sample_model(some_model());
  EXPECT_DOUBLE_EQ(both.friction, 0.6);
  EXPECT_DOUBLE_EQ(both.wall_friction, 0.15);
}

TEST(EffectLibrary, ImagingErrorsChangeTheAcquisitionAndNotTheScanTheReconstructionAssumes) {
  xray::CtParams nominal;
  nominal.scan.beam = xray::Beam::parallel;
  nominal.scan.binning = 1;
  nominal.scan.detector_pixel_pitch = 2e-6;
  nominal.scan.axis_offset = 3e-6;  // a known offset (the rotation-axis effect): kept
  const std::vector<EffectSetting> settings = {
      {"beam_hardening", {0.5}}, {"centre_of_rotation", {5e-6}}, {"detector_blur", {3e-6}}};
  const EffectSet set(settings);
  const ImagingErrors errors = set.imaging_errors();
  const xray::CtParams acquired = with_imaging_errors(nominal, errors);
  EXPECT_EQ(acquired.beam.spectral, xray::Spectral::polychromatic);
  EXPECT_DOUBLE_EQ(acquired.beam.spectrum.variance_fraction, 0.5);
  EXPECT_DOUBLE_EQ(acquired.beam.spectrum.centre_keV, nominal.beam.effective_energy_keV);
  EXPECT_DOUBLE_EQ(acquired.scan.axis_offset, 8e-6);
  // 3 um at 2 um pixels is 1.5 pixels, in quadrature with the nominal 0.8.
  EXPECT_TRUE(acquired.detector.blur.enabled);
  EXPECT_NEAR(acquired.detector.blur.sigma, std::hypot(0.8, 1.5), 1e-12);
  EXPECT_TRUE(acquired.validate().empty());
  // The nominal scan is untouched, and no errors give the nominal acquisition.
  EXPECT_EQ(nominal.beam.spectral, xray::Spectral::monochromatic);
  EXPECT_EQ(nominal.scan.axis_offset, 3e-6);
  const xray::CtParams same = with_imaging_errors(nominal, ImagingErrors{});
  EXPECT_EQ(same.beam.spectral, nominal.beam.spectral);
  EXPECT_EQ(same.scan.axis_offset, nominal.scan.axis_offset);
  EXPECT_EQ(same.detector.blur.sigma, nominal.detector.blur.sigma);
}

}  // namespace
}  // namespace vmst::instrument
