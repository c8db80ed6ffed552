// Periodic images and the Lees-Edwards boundary in y (Domain::is_lees_edwards): the image of
// the cell at +L_y is displaced by State::lees_edwards.offset along x and moves at its
// velocity, so the shear is carried across the boundary by the contacts themselves; nothing
// imposes a homogeneous profile on the bulk (chapter section 2.3.1).
#include <cmath>

#include "engine.h"

namespace vmst::dem {

void image_offsets(const Model& model, const State& state, std::vector<Eigen::Vector3d>& shift,
                   std::vector<Eigen::Vector3d>& velocity) {
  const Eigen::Vector3d length = model.domain.length();
  const bool is_sheared = model.domain.is_lees_edwards;
  const double offset = is_sheared ? state.lees_edwards.offset : 0.0;
  const double jump = is_sheared ? state.lees_edwards.velocity : 0.0;
  shift.resize(27);
  velocity.resize(27);
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sz = -1; sz <= 1; ++sz) {
        const int code = image_code(sx, sy, sz);
        shift[code] = Eigen::Vector3d(sx * length.x() + sy * offset, sy * length.y(), sz * length.z());
        velocity[code] = Eigen::Vector3d(sy * jump, 0, 0);
      }
}

void update_images(const Model& model, const State& state, Workspace& ws) {
  image_offsets(model, state, ws.image_shift, ws.image_velocity);
}

void wrap_into_box(const Model& model, State& state) {
  const Domain& domain = model.domain;
  const Eigen::Vector3d length = domain.length();
  ParticleState& p = state.particles;
  LeesEdwardsState& le = state.lees_edwards;
  if (domain.is_lees_edwards) {
    le.offset -= length.x() * std::floor(le.offset / length.x() + 0.5);
    le.offset_ref = le.offset;
    // y first: crossing it moves x, which is wrapped afterwards.
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double crossings = std::floor((p.y[i] - domain.lo.y()) / length.y());
      if (crossings == 0) continue;
      p.y[i] -= crossings * length.y();
      p.x[i] -= crossings * le.offset;
      p.vx[i] -= crossings * le.velocity;
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (!domain.is_periodic[k] || (k == 1 && domain.is_lees_edwards)) continue;
    std::vector<double>& c = k == 0 ? p.x : k == 1 ? p.y : p.z;
    for (auto& v : c) v -= length[k] * std::floor((v - domain.lo[k]) / length[k]);
  }
}

}  // namespace vmst::dem
