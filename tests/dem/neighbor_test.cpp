#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>
#include <utility>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

using testing::box_model;
using testing::frictionless;
using testing::hertz_laws;

// Random polydisperse particles in a box (possibly periodic); no physics needed.
State random_particles(std::size_t n, double length, std::uint64_t seed) {
  State state;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t k = 0; k < n; ++k)
    state.particles.add_sphere(3 * k + 5, Eigen::Vector3d(u(g), u(g), u(g)) * length, 10e-6 + 5e-6 * u(g), 2500);
  return state;
}

// Pairs (by id, lower first) within r_i + r_j + skin, by brute force with the minimum image.
std::set<std::pair<std::uint64_t, std::uint64_t>> brute_force(const Model& model, const ParticleState& p) {
  std::set<std::pair<std::uint64_t, std::uint64_t>> pairs;
  const Eigen::Vector3d length = model.domain.length();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      Eigen::Vector3d d = testing::position(p, i) - testing::position(p, j);
      for (int k = 0; k < 3; ++k)
        if (model.domain.is_periodic[k]) d[k] -= length[k] * std::nearbyint(d[k] / length[k]);
      const double cut = p.radius[i] + p.radius[j] + model.neighbor.skin;
      if (d.norm() < cut) pairs.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
  return pairs;
}

std::set<std::pair<std::uint64_t, std::uint64_t>> listed(const State& state) {
  std::set<std::pair<std::uint64_t, std::uint64_t>> pairs;
  const ParticleState& p = state.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = state.contacts.offsets[i]; k < state.contacts.offsets[i + 1]; ++k) {
      const std::uint64_t a = p.id[i], b = p.id[state.contacts.partner[k]];
      EXPECT_LT(a, b) << "the owner of an entry has the lower id";
      EXPECT_TRUE(pairs.insert({a, b}).second) << "pair listed twice";
    }
  return pairs;
}

class NeighborList : public ::testing::TestWithParam<bool> {};

TEST_P(NeighborList, EqualsBruteForce) {
  const bool is_periodic = GetParam();
  const Model model = box_model(hertz_laws(1e7, 0, frictionless()), 250e-6, is_periodic, 1e-8);
  State state = random_particles(1500, 250e-6, 17);
  Workspace ws(model, state);
  for (int round = 0; round < 3; ++round) {  // the third build reorders too (reorder_every = 20: first build)
    build_contact_list(model, state, ws);
    EXPECT_EQ(listed(state), brute_force(model, state.particles));
    // Move everything a little and rebuild.
    for (auto& x : state.particles.x) x += 3e-6;
  }
}

INSTANTIATE_TEST_SUITE_P(Boxes, NeighborList, ::testing::Values(false, true));

TEST(NeighborList, HistorySurvivesRebuildAndReordering) {
  Model model = box_model(hertz_laws(1e7, 0, frictionless()), 200e-6, true, 1e-8);
  model.neighbor.reorder_every = 1;  // every build reorders
  State state = random_particles(800, 200e-6, 5);
  Workspace ws(model, state);
  build_contact_list(model, state, ws);
  // Mark every entry with values derived from its pair's ids.
  std::map<std::pair<std::uint64_t, std::uint64_t>, double> marks;
  ParticleState& p = state.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = state.contacts.offsets[i]; k < state.contacts.offsets[i + 1]; ++k) {
      auto& h = state.contacts.history[k];
      const std::uint64_t a = p.id[i], b = p.id[state.contacts.partner[k]];
      if ((a + b) % 3 == 0) continue;  // leave some fresh: they must stay fresh
      h.is_touching = true;
      h.age = 1e-3 * static_cast<double>(a) + 1e-7 * static_cast<double>(b);
      h.tangential_spring = Eigen::Vector3d(static_cast<double>(a), static_cast<double>(b), 1);
      marks[{a, b}] = h.age;
    }
  ASSERT_GT(marks.size(), 100u);
  // Shuffle the index order by hand as well, then rebuild (which reorders again).
  std::vector<std::uint32_t> order(p.size());
  for (std::uint32_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::uint32_t>(order.size() - 1 - k);
  std::vector<double> sd;
  std::vector<std::uint64_t> si;
  std::vector<std::int32_t> sm;
  // The list refers to indices: permuting particles requires remapping it; emulate what a
  // rebuild after reordering sees by permuting and remapping the owners' rows.
  State shuffled = state;
  shuffled.particles.permute(order, sd, si, sm);
  {
    // Rebuild the list structure for the permuted order so that build_contact_list can read it.
    ContactList& list = shuffled.contacts;
    const ContactList& old = state.contacts;
    std::vector<std::uint32_t> new_index(order.size());
    for (std::uint32_t k = 0; k < order.size(); ++k) new_index[order[k]] = k;
    list.offsets.assign(order.size() + 1, 0);
    list.partner.clear(), list.image.clear(), list.history.clear();
    for (std::uint32_t k = 0; k < order.size(); ++k) {
      const std::uint32_t i = order[k];
      for (std::uint32_t e = old.offsets[i]; e < old.offsets[i + 1]; ++e) {
        list.partner.push_back(new_index[old.partner[e]]);
        list.image.push_back(old.image[e]);
        list.history.push_back(old.history[e]);
      }
      list.offsets[k + 1] = static_cast<std::uint32_t>(list.partner.size());
    }
  }
  const std::vector<std::uint64_t> before = shuffled.particles.id;
  build_contact_list(model, shuffled, ws);
  EXPECT_NE(shuffled.particles.id, before) << "the build reordered the particles";
  std::size_t found = 0;
  const ParticleState& q = shuffled.particles;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (std::uint32_t k = shuffled.contacts.offsets[i]; k < shuffled.contacts.offsets[i + 1]; ++k) {
      const auto& h = shuffled.contacts.history[k];
      const std::uint64_t a = q.id[i], b = q.id[shuffled.contacts.partner[k]];
      const auto it = marks.find({a, b});
      if (it == marks.end()) {
        EXPECT_FALSE(h.is_touching) << a << "-" << b;
        continue;
      }
      ++found;
      EXPECT_TRUE(h.is_touching);
      EXPECT_EQ(h.age, it->second);
      EXPECT_EQ(h.tangential_spring, Eigen::Vector3d(static_cast<double>(a), static_cast<double>(b), 1));
    }
  EXPECT_EQ(found, marks.size());
}

}  // namespace
}  // namespace vmst::dem
