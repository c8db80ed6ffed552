// Linking: the exact sub-network solver against brute force, no size cap, and tracking under
// a prescribed torsional field with an erf profile (0.5 deg and 5 deg steps, with and without
// the local-shear-deformation prior).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <random>

#include "vmst/analysis/shear.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/track.h"
#include "vmst/analysis/truth.h"

namespace vmst::analysis {
namespace {

ParticleTable points(const std::vector<std::array<double, 3>>& p) {
  ParticleTable t;
  for (std::size_t i = 0; i < p.size(); ++i) {
    t.id.push_back(std::int64_t(i));
    t.x.push_back(p[i][0]), t.y.push_back(p[i][1]), t.z.push_back(p[i][2]);
    t.radius.push_back(0.0), t.material.push_back(-1);
  }
  return t;
}

// Minimum of the objective over every assignment (each row: a distinct column within R, or none).
double brute_force(const ParticleTable& a, const ParticleTable& b, double r) {
  const double r2 = r * r;
  std::vector<char> used(b.size(), 0);
  std::function<double(std::size_t)> best = [&](std::size_t i) -> double {
    if (i == a.size()) return 0.0;
    double top = r2 + best(i + 1);
    for (std::size_t j = 0; j < b.size(); ++j) {
      if (used[j]) continue;
      const double dx = a.x[i] - b.x[j], dy = a.y[i] - b.y[j], dz = a.z[i] - b.z[j];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 > r2) continue;
      used[j] = 1;
      top = std::min(top, d2 + best(i + 1));
      used[j] = 0;
    }
    return top;
  };
  return best(0);
}

TEST(Link, SubnetsAreSolvedExactly) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const int na = 2 + int(rng() % 6), nb = 2 + int(rng() % 6);
    std::vector<std::array<double, 3>> pa, pb;
    for (int i = 0; i < na; ++i) pa.push_back({u(rng), u(rng), u(rng)});
    for (int j = 0; j < nb; ++j) pb.push_back({u(rng), u(rng), u(rng)});
    const ParticleTable a = points(pa), b = points(pb);
    const double r = 0.3 + 0.5 * u(rng);
    const Links links = link_frames(a, b, LinkParams{r});
    EXPECT_NEAR(links.cost, brute_force(a, b, r), 1e-12) << "trial " << trial;
    std::vector<int> hits(b.size(), 0);
    for (auto t : links.target)
      if (t >= 0) ++hits[std::size_t(t)];
    for (int h : hits) EXPECT_LE(h, 1);
  }
}

TEST(Link, HugeSubnetIsSolvedWithoutCap) {
  // 1000 points on a jittered lattice with spacing 1, shifted by 0.4; R = 1.5 joins them all
  // into one sub-network of 2000 nodes (trackpy stops at 30). The optimum is the identity.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> jitter(0.0, 0.02);
  std::vector<std::array<double, 3>> pa, pb;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) {
        pa.push_back({i + jitter(rng), j + jitter(rng), k + jitter(rng)});
        pb.push_back(
            {pa.back()[0] + 0.4 + jitter(rng), pa.back()[1] + jitter(rng), pa.back()[2] + jitter(rng)});
      }
  const Links links = link_frames(points(pa), points(pb), LinkParams{1.5});
  EXPECT_EQ(links.largest_subnet, 2000u);
  ASSERT_EQ(links.linked, 1000u);
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(links.target[i], std::int64_t(i));
}

// Torsion of a dense cylindrical packing: R_c = 10 d, height 12 d, w_sb = 2 d; ten 0.5 deg
// steps with non-affine noise; detections with localisation noise, dropouts, shuffled rows.
class Torsion : public ::testing::Test {
 protected:
  static constexpr double kD = 14.0;  // diameter [voxels]; lengths below in voxels
  static void SetUpTestSuite() {
    const double rc = 10 * kD, height = 12 * kD;
    auto s = synthetic::pack_cylinder(rc, height, kD, 0.5, 21);
    field_ = {0.5 * kDegree, 0.5 * height, 2 * kD};
    std::mt19937_64 rng(22);
    std::normal_distribution<double> non_affine(0.0, 0.02 * kD), loc(0.0, 0.01 * kD);
    std::vector<std::array<double, 3>> truth;
    for (const auto& p : s) truth.push_back({p.x, p.y, p.z});
    for (int f = 0; f <= 10; ++f) {
      if (f > 0)
        for (auto& p : truth) {
          p = field_.apply(p[0], p[1], p[2]);
          for (auto& c : p) c += non_affine(rng);
        }
      ParticleTable t;
      std::vector<std::int64_t> ids;
      std::vector<std::size_t> order(truth.size());
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      for (auto i : order) {
        if (std::uniform_real_distribution<double>(0, 1)(rng) < 0.002) continue;  // missed detection
        t.id.push_back(std::int64_t(t.size()));
        t.x.push_back(truth[i][0] + loc(rng)), t.y.push_back(truth[i][1] + loc(rng)),
            t.z.push_back(truth[i][2] + loc(rng));
        t.radius.push_back(0.5 * kD), t.material.push_back(0);
        ids.push_back(std::int64_t(i));
      }
      frames_.push_back(t);
      truth_ids_.push_back(ids);
    }
  }
  // The prior as the 2D local shear deformation would give it: 10 equal-area rings, slices
  // every 0.5 d, with an error of 0.3 deg (sign alternating between slices).
  static LocalShearDeformation prior(double total_angle) {
    LocalShearDeformation p;
    const double rc = 10 * kD;
    for (int i = 0; i <= 10; ++i) p.ring_edges.push_back(rc * std::sqrt(i / 10.0));
    for (int i = 0; i < 10; ++i)
      p.ring_radius.push_back(
          std::sqrt(0.5 * (p.ring_edges[i] * p.ring_edges[i] + p.ring_edges[i + 1] * p.ring_edges[i + 1])));
    for (double z = 0; z <= 12 * kD; z += 0.5 * kD) p.z.push_back(z);
    for (std::size_t s = 0; s < p.z.size(); ++s)
      for (int i = 0; i < 10; ++i) {
        p.angle.push_back(total_angle * field_.v(p.z[s]) + (s % 2 ? 0.3 : -0.3) * kDegree);
        p.shift.push_back(0.0);
        p.correlation.push_back(1.0);
      }
    return p;
  }
  static inline synthetic::Torsion field_;
  static inline std::vector<ParticleTable> frames_;
  static inline std::vector<std::vector<std::int64_t>> truth_ids_;
};

TEST_F(Torsion, SmallStepsLinkWithHighPurity) {
  for (int f = 0; f < 10; ++f) {
    const Links links = link_frames(frames_[f], frames_[f + 1], LinkParams{0.5 * kD});
    const LinkScore s = score_links(links, truth_ids_[f], truth_ids_[f + 1]);
    EXPECT_GE(s.purity, 0.999) << "step " << f;
    EXPECT_GE(s.efficiency, 0.995) << "step " << f;
  }
}

TEST_F(Torsion, LargeStepsNeedThePrior) {
  const LinkParams params{0.5 * kD};
  const Links with = link_frames(predict(frames_[0], prior(5 * kDegree)), frames_[10], params);
  const Links without = link_frames(frames_[0], frames_[10], params);
  const LinkScore a = score_links(with, truth_ids_[0], truth_ids_[10]);
  const LinkScore b = score_links(without, truth_ids_[0], truth_ids_[10]);
  std::printf("5 deg, prior: eff %.4f purity %.4f cl %.4f; no prior: eff %.4f purity %.4f cl %.4f (N=%zu)\n",
              a.efficiency, a.purity, a.correct_of_linkable, b.efficiency, b.purity, b.correct_of_linkable,
              a.rows);
  EXPECT_GE(a.efficiency, 0.99);
  EXPECT_GE(a.purity, 0.995);
  // Without the prior the outer rings move by more than half a diameter: far fewer correct links.
  EXPECT_LT(b.correct_of_linkable, a.correct_of_linkable - 0.05);
}

TEST_F(Torsion, LargeStepTracksAgreeWithComposedSmallSteps) {
  const LinkParams params{0.5 * kD};
  std::vector<std::int64_t> composed(frames_[0].size());
  std::iota(composed.begin(), composed.end(), 0);
  for (int f = 0; f < 10; ++f) {
    const Links links = link_frames(frames_[f], frames_[f + 1], params);
    for (auto& c : composed)
      if (c >= 0) c = links.target[std::size_t(c)];
  }
  const Links direct = link_frames(predict(frames_[0], prior(5 * kDegree)), frames_[10], params);
  std::size_t both = 0, same = 0;
  for (std::size_t i = 0; i < composed.size(); ++i) {
    if (composed[i] < 0 || direct.target[i] < 0) continue;
    ++both;
    same += composed[i] == direct.target[i];
  }
  std::printf("5 deg vs composed 0.5 deg: %zu of %zu identical\n", same, both);
  ASSERT_GT(both, composed.size() * 9 / 10);
  EXPECT_GE(double(same) / double(both), 0.995);
}

TEST_F(Torsion, TracksKeepStableIds) {
  std::vector<Links> links;
  for (int f = 0; f < 10; ++f) links.push_back(link_frames(frames_[f], frames_[f + 1], LinkParams{0.5 * kD}));
  const Tracks tracks = build_tracks(frames_, links);
  std::size_t rows = 0;
  for (const auto& f : frames_) rows += f.size();
  EXPECT_EQ(tracks.size(), rows);
  EXPECT_LE(id_switches(tracks, truth_ids_), rows / 1000);
  // A track id never appears twice in one frame.
  for (const auto& ids : tracks.ids) {
    std::vector<std::int64_t> sorted = ids;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  }
}

ParticleTable table(std::vector<std::int64_t> id, std::vector<double> x) {
  ParticleTable t;
  t.id = std::move(id);
  t.x = std::move(x);
  t.y.assign(t.id.size(), 0.0);
  t.z.assign(t.id.size(), 0.0);
  t.radius.assign(t.id.size(), 1.0);
  t.material.assign(t.id.size(), -1);
  return t;
}

// The first frame's rows followed through the links, lost from the frame their link breaks.
TEST(Follow, TheFirstFramesParticlesAreFollowedThroughTheLinksUntilALinkIsLost) {
  const std::vector<ParticleTable> frames = {table({10, 11, 12}, {0, 1, 2}), table({5, 6, 7}, {1.1, 0.1, 2.1}),
                                             table({8, 9}, {0.2, 1.2})};
  std::vector<Links> links(2);
  links[0].target = {1, 0, 2};
  links[1].target = {1, 0, -1};
  const std::vector<ParticleTable> followed = follow_first_frame(frames, links);
  ASSERT_EQ(followed.size(), 3u);
  for (const ParticleTable& t : followed) EXPECT_EQ(t.id, (std::vector<std::int64_t>{10, 11, 12}));
  EXPECT_EQ(followed[1].x, (std::vector<double>{0.1, 1.1, 2.1}));
  EXPECT_EQ(followed[2].x[0], 0.2);
  EXPECT_EQ(followed[2].x[1], 1.2);
  EXPECT_TRUE(std::isnan(followed[2].x[2]));  // its link into frame 2 was lost
  links[1].target = {1, 0};
  EXPECT_THROW(follow_first_frame(frames, links), std::invalid_argument);  // frame 1 has 3 rows
}

// Matched by id, not by row: b is a in another row order, moved 1 um more along x in frame 1.
TEST(Follow, TwoSetsOfFramesAreComparedBeadByBeadById) {
  const double um = 1e-6;
  const std::vector<ParticleTable> a = {table({1, 2, 3, 4}, {0, 10 * um, 20 * um, 30 * um}),
                                        table({1, 2, 3, 4}, {2 * um, 12 * um, 22 * um, 32 * um})};
  std::vector<ParticleTable> b = {table({4, 3, 2, 1}, {30 * um, 20 * um, 10 * um, 0}),
                                  table({4, 3, 2, 1}, {33 * um, 23 * um, 13 * um, 3 * um})};
  b[1].x[0] = std::numeric_limits<double>::quiet_NaN();  // bead 4 lost in b's frame 1
  const std::vector<FrameComparison> c = compare_by_id(a, b);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].compared, 4u);
  EXPECT_EQ(c[0].median_distance, 0.0);
  EXPECT_EQ(c[1].compared, 3u);
  EXPECT_NEAR(c[1].median_distance, um, 1e-15);
  EXPECT_NEAR(c[1].p90_distance, um, 1e-15);
  EXPECT_EQ(c[1].displaced, 3u);
  EXPECT_NEAR(c[1].displacement_difference_rms, um, 1e-15);
  EXPECT_NEAR(c[1].displacement_rms, 2 * um, 1e-15);
  b.pop_back();
  EXPECT_THROW(compare_by_id(a, b), std::invalid_argument);
}

}  // namespace
}  // namespace vmst::analysis
