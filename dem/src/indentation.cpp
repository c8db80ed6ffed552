#include "vmst/dem/indentation.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vmst::dem {

namespace {
void positive(std::vector<std::string>& out, const char* name, double v) {
  if (!(v > 0) || !std::isfinite(v)) out.push_back(std::string(name) + ": must be positive and finite");
}
double sphere_mass(double radius, double density) { return density * 4.0 / 3.0 * M_PI * radius * radius * radius; }
}  // namespace

std::vector<std::string> IndentationParams::validate() const {
  std::vector<std::string> out;
  positive(out, "radius", radius);
  positive(out, "density", density);
  if (indenter == Indenter::kSphere) positive(out, "indenter_radius", indenter_radius);
  if (peak_depths.empty()) out.push_back("peak_depths: at least one cycle is needed");
  for (std::size_t i = 0; i < peak_depths.size(); ++i) {
    const std::string at = "peak_depths[" + std::to_string(i) + "]";
    if (!(peak_depths[i] > 0) || !std::isfinite(peak_depths[i])) out.push_back(at + ": must be positive");
    if (i > 0 && !(peak_depths[i] > peak_depths[i - 1])) out.push_back(at + ": must exceed the previous depth");
    if (!(peak_depths[i] < radius)) out.push_back(at + ": must be smaller than the radius");
  }
  positive(out, "speed", speed);
  positive(out, "hold_time", hold_time);
  if (points_per_load < 2) out.push_back("points_per_load: must be >= 2");
  if (hold_points < 1) out.push_back("hold_points: must be >= 1");
  if (!(unload_end_fraction >= 0 && unload_end_fraction < 1)) out.push_back("unload_end_fraction: must be in [0, 1)");
  return out;
}

double IndentationParams::r_eff() const {
  if (indenter == Indenter::kFlatPunch) return radius;
  return radius * indenter_radius / (radius + indenter_radius);
}

double IndentationParams::m_eff() const {
  const double m = sphere_mass(radius, density);
  if (indenter == Indenter::kFlatPunch) return m;
  const double m_j = sphere_mass(indenter_radius, density);
  return m * m_j / (m + m_j);
}

void throw_if_invalid(const IndentationParams& p) {
  const std::vector<std::string> problems = p.validate();
  if (problems.empty()) return;
  std::ostringstream msg;
  msg << "invalid indentation parameters:";
  for (const auto& s : problems) msg << "\n  " << s;
  throw std::invalid_argument(msg.str());
}

}  // namespace vmst::dem
