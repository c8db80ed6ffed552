// Polydisperse particle sizes: uniform in [d_min, d_max], lognormal by median and geometric
// standard deviation (optionally truncated), or a tabulated cumulative distribution by
// number such as sieve data x10 / x50 / x90 (linear interpolation of the inverse CDF).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace vmst::dem {

struct SizeDistribution {
  enum class Kind { uniform, lognormal, tabulated };
  Kind kind = Kind::uniform;
  // uniform: diameters uniform by number in [d_min, d_max] [m].
  // lognormal and tabulated: d_min / d_max truncate the distribution (0: no truncation); the
  // defaults are the uniform sieve cut, so a hand-built table sets them (from_x10_x50_x90 sets 0).
  double d_min = 27e-6;
  double d_max = 32e-6;
  double median = 30e-6;        // lognormal: x50 [m]
  double geometric_sd = 1.3;    // lognormal: exp(sigma of ln d), > 1
  // tabulated: diameters [m] ascending and their cumulative fractions in [0, 1] ascending,
  // first 0 and last 1, e.g. {x0, x10, x50, x90, x100} with {0, 0.1, 0.5, 0.9, 1}.
  std::vector<double> table_diameter;
  std::vector<double> table_cumulative;

  std::vector<std::string> validate() const;  // every problem, empty when valid

  // One diameter from a uniform random number u in [0, 1) (the inverse CDF), so that a
  // size sequence is reproducible from a seed whatever the generator.
  double diameter_at(double u) const;
  // Largest and smallest diameter that can be drawn.
  double largest() const;
  double smallest() const;
  // tabulated: the table's cumulative fraction at diameter d, before truncation.
  double table_cdf(double d) const;
  // Tabulated distribution from x10, x50 and x90, closed by extrapolating the end segments
  // linearly to the 0 and 1 quantiles (clamped at a positive diameter).
  static SizeDistribution from_x10_x50_x90(double x10, double x50, double x90);
};

// n diameters drawn from the distribution with a seeded 64-bit Mersenne twister.
std::vector<double> sample_diameters(const SizeDistribution& distribution, std::size_t n, std::uint64_t seed);

}  // namespace vmst::dem
