#include "vmst/dem/model.h"

#include <cmath>

namespace vmst::dem {
namespace {

void prefixed(std::vector<std::string>& out, const std::string& prefix, const std::vector<std::string>& problems) {
  for (const auto& p : problems) out.push_back(prefix + p);
}

}  // namespace

std::vector<std::string> Domain::validate() const {
  std::vector<std::string> problems;
  for (int k = 0; k < 3; ++k)
    if (!(hi[k] > lo[k]) || !std::isfinite(hi[k] - lo[k]))
      problems.push_back("hi must exceed lo in direction " + std::to_string(k));
  if (dimension != 2 && dimension != 3) problems.push_back("dimension must be 2 or 3");
  if (dimension == 2 && is_periodic[2]) problems.push_back("a 2D domain cannot be periodic in z");
  if (is_lees_edwards && !(is_periodic[0] && is_periodic[1]))
    problems.push_back("Lees-Edwards in y needs periodic x and y");
  return problems;
}

std::vector<std::string> IntegrationParams::validate() const {
  std::vector<std::string> problems;
  if (time_step < 0 || !std::isfinite(time_step)) problems.push_back("time_step must be >= 0 (0: automatic)");
  if (!(time_step_fraction > 0 && time_step_fraction <= 0.5)) problems.push_back("time_step_fraction must be in (0, 0.5]");
  if (!(collision_velocity > 0)) problems.push_back("collision_velocity must be positive");
  if (!gravity.allFinite()) problems.push_back("gravity must be finite");
  return problems;
}

std::vector<std::string> NeighborParams::validate() const {
  std::vector<std::string> problems;
  if (!(skin > 0)) problems.push_back("skin must be positive");
  if (reorder_every < 0) problems.push_back("reorder_every must be >= 0");
  return problems;
}

std::vector<std::string> FailureParams::validate() const {
  std::vector<std::string> problems;
  if (!(max_overlap_fraction > 0)) problems.push_back("max_overlap_fraction must be positive");
  if (max_radius < 0) problems.push_back("max_radius must be >= 0");
  return problems;
}

std::vector<std::string> Model::validate(double particles_max_diameter) const {
  std::vector<std::string> problems;
  prefixed(problems, "domain: ", domain.validate());
  prefixed(problems, "integration: ", integration.validate());
  prefixed(problems, "neighbor: ", neighbor.validate());
  prefixed(problems, "failure: ", failure.validate());
  const Eigen::Vector3d length = domain.length();
  for (int k = 0; k < 3; ++k)
    if (domain.is_periodic[k] && length[k] < 3 * (particles_max_diameter + neighbor.skin))
      problems.push_back("domain: a periodic length must be at least 3 (d_max + skin), direction " + std::to_string(k));
  for (std::size_t f = 0; f < features.size(); ++f) {
    const WallFeature& w = features[f];
    const std::string where = "features[" + std::to_string(f) + "]: ";
    if (w.body >= bodies.size()) problems.push_back(where + "body index out of range");
    if (w.kind == WallFeature::Kind::plane && std::abs(w.normal.norm() - 1) > 1e-12)
      problems.push_back(where + "plane normal must be a unit vector");
    if (w.kind == WallFeature::Kind::cylinder_inside && !(w.radius > 0)) problems.push_back(where + "radius must be positive");
    if (w.kind == WallFeature::Kind::box && !(w.half_extent.minCoeff() > 0))
      problems.push_back(where + "box half extents must be positive");
  }
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const WallBody& body = bodies[b];
    const bool is_driven = body.is_force_controlled[0] || body.is_force_controlled[1] || body.is_force_controlled[2];
    if (is_driven && !(body.mass > 0))
      problems.push_back("bodies[" + std::to_string(b) + "] (" + body.name + "): a force-controlled body needs a mass");
    if (body.reach < 0) problems.push_back("bodies[" + std::to_string(b) + "]: reach must be >= 0");
  }
  return problems;
}

}  // namespace vmst::dem
