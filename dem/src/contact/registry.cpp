#include "vmst/dem/contact/registry.h"

#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "checks.h"

namespace vmst::dem::contact {

std::vector<std::string> WallParams::validate() const {
  detail::Problems p;
  detail::require_non_negative(p, "e_el", e_el);
  detail::require_non_negative(p, "damping", damping);
  if (mu) detail::require_non_negative(p, "mu", *mu);
  return p;
}

template <class LawParams>
std::vector<std::string> ContactLawParams<LawParams>::validate() const {
  constexpr bool kIsHertz = std::is_same_v<LawParams, HertzAdhesiveParams>;
  detail::Problems p;
  if (materials.empty()) p.push_back("materials: at least one material is needed");
  for (std::size_t m = 0; m < materials.size(); ++m) {
    const std::string at = "materials[" + std::to_string(m) + "]";
    detail::nest(p, at + ".normal", materials[m].normal.validate());
    detail::nest(p, at + ".friction", materials[m].friction.validate());
    detail::nest(p, at + ".wall", materials[m].wall.validate());
    if (!kIsHertz && !(materials[m].wall.e_el > 0))
      p.push_back(at + ".wall.e_el: must be positive: walls are Hertzian (model 1), and this law has no E_el to take");
  }
  const int count = static_cast<int>(materials.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::string at = "pairs[" + std::to_string(k) + "]";
    const auto& o = pairs[k];
    if (o.material_i < 0 || o.material_i >= count)
      p.push_back(at + ".material_i: no such material (" + std::to_string(o.material_i) + ")");
    if (o.material_j < 0 || o.material_j >= count)
      p.push_back(at + ".material_j: no such material (" + std::to_string(o.material_j) + ")");
    for (std::size_t l = 0; l < k; ++l) {
      const auto& q = pairs[l];
      if ((q.material_i == o.material_i && q.material_j == o.material_j) ||
          (q.material_i == o.material_j && q.material_j == o.material_i))
        p.push_back(at + ": the same pair as pairs[" + std::to_string(l) + "]");
    }
    detail::nest(p, at + ".normal", o.normal.validate());
    detail::nest(p, at + ".friction", o.friction.validate());
  }
  detail::require_positive(p, "scales.mean_diameter", scales.mean_diameter);
  detail::require_positive(p, "scales.mean_r_eff", scales.mean_r_eff);
  return p;
}

template struct ContactLawParams<HertzAdhesiveParams>;
template struct ContactLawParams<LinearAgingParams>;
template struct ContactLawParams<ElastoplasticCementParams>;

std::vector<std::string> validate(const ContactParams& params) {
  return std::visit([](const auto& p) { return p.validate(); }, params);
}

namespace {

template <class Law>
PairTable<Law> make_table(const ContactLawParams<typename Law::Params>& params) {
  const auto& materials = params.materials;
  const int count = static_cast<int>(materials.size());
  PairTable<Law> table;
  table.material_count = count;
  table.pairs.resize(static_cast<std::size_t>(count * count));
  for (int i = 0; i < count; ++i) {
    for (int j = 0; j < count; ++j) {
      const auto& a = materials[static_cast<std::size_t>(i)];
      const auto& b = materials[static_cast<std::size_t>(j)];
      typename Law::Params normal = i == j ? a.normal : mix(a.normal, b.normal);
      FrictionParams friction = i == j ? a.friction : mix(a.friction, b.friction);
      for (const auto& o : params.pairs) {
        if ((o.material_i == i && o.material_j == j) || (o.material_i == j && o.material_j == i)) {
          normal = o.normal;
          friction = o.friction;
        }
      }
      table.pairs[static_cast<std::size_t>(i * count + j)] = {Law(normal, params.scales), Friction(friction)};
    }
  }
  for (const auto& m : materials) {
    HertzAdhesiveParams wall{.e_el = m.wall.e_el, .damping = m.wall.damping, .f_adh = 0};
    if constexpr (std::is_same_v<Law, HertzAdhesive>) {
      if (m.wall.e_el == 0) wall = {.e_el = m.normal.e_el, .damping = m.normal.damping, .f_adh = 0};
    }
    FrictionParams wall_friction = m.friction;
    if (m.wall.mu) wall_friction.mu = *m.wall.mu;
    table.walls.push_back({HertzAdhesive(wall, params.scales), Friction(wall_friction)});
  }
  return table;
}

}  // namespace

ContactModel make_contact_model(const ContactParams& params) {
  const auto problems = validate(params);
  if (!problems.empty()) {
    std::ostringstream s;
    s << "invalid contact parameters:";
    for (const auto& p : problems) s << "\n  " << p;
    throw std::invalid_argument(s.str());
  }
  return std::visit(
      [](const auto& p) -> ContactModel {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, ContactLawParams<HertzAdhesiveParams>>) return make_table<HertzAdhesive>(p);
        else if constexpr (std::is_same_v<P, ContactLawParams<LinearAgingParams>>) return make_table<LinearAging>(p);
        else return make_table<ElastoplasticCement>(p);
      },
      params);
}

double shortest_collision_time(const ContactModel& model, double radius, double mass, double v) {
  return std::visit(
      [&](const auto& table) {
        double t = std::numeric_limits<double>::infinity();
        for (const auto& pair : table.pairs) t = std::min(t, collision_time(pair, 0.5 * radius, 0.5 * mass, v));
        for (const auto& wall : table.walls) t = std::min(t, collision_time(wall, radius, mass, v));
        return t;
      },
      model);
}

}  // namespace vmst::dem::contact
