#include "vmst/dem/lammps.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace vmst::dem {

contact::ContactModel equivalent_laws(const LammpsGranular& s) {
  const double e_el = s.youngs_modulus / (2 * (1 - s.poisson_ratio * s.poisson_ratio));
  const double g_eff = s.youngs_modulus / (4 * (1 + s.poisson_ratio) * (2 - s.poisson_ratio));
  const double r = s.mean_diameter / 2;
  const double r_eff = r / 2;
  const double m_eff = 0.5 * s.density * 4.0 / 3.0 * M_PI * r * r * r;
  const double a = std::sqrt(r_eff * s.reference_overlap);  // contact radius

  contact::ContactLawParams<contact::HertzAdhesiveParams> params;
  contact::MaterialParams<contact::HertzAdhesiveParams> material;
  material.normal.e_el = e_el;
  material.normal.damping = s.eta_n0 * std::sqrt(m_eff * r_eff) / std::sqrt(4.0 / 3.0 * e_el);
  material.normal.f_adh = 0;
  contact::FrictionParams& f = material.friction;
  f.k_t = 8 * g_eff * a;
  const double gamma_t = s.eta_n0 * a * m_eff;  // LAMMPS mindlin damping 1.0 x the normal one
  f.gamma_t_ratio = gamma_t / std::sqrt(f.k_t * m_eff);
  f.mu = s.mu;
  f.k_r = s.k_roll;
  f.gamma_r_ratio = s.gamma_roll / std::sqrt(s.k_roll * m_eff);
  f.mu_r = s.mu_roll;
  f.mu_r_load = 0;
  // Marshall: torque stiffness k_t a^2 / 2, damping gamma_t a^2 / 2, threshold 2/3 mu a F_n.
  f.k_o = 0.5 * f.k_t * a * a / (r_eff * r_eff);
  f.gamma_o_ratio = 0.5 * gamma_t * a * a / (r_eff * r_eff) / std::sqrt(f.k_o * m_eff);
  f.mu_o = 2.0 / 3.0 * s.mu * a / r_eff;
  params.materials.push_back(material);
  return contact::make_contact_model(params);
}

std::string lammps_model(const LammpsGranular& s) {
  char text[512];
  std::snprintf(text, sizeof text,
                "hertz/material %.9g %.9g %.9g tangential mindlin NULL 1.0 %.9g rolling sds %.9g %.9g %.9g "
                "twisting marshall damping viscoelastic",
                s.youngs_modulus, s.eta_n0, s.poisson_ratio, s.mu, s.k_roll, s.gamma_roll, s.mu_roll);
  return text;
}

std::string lammps_data_file(const Model& model, const State& state) {
  const ParticleState& p = state.particles;
  double z_top = 0;
  for (double z : p.z) z_top = std::max(z_top, z);
  std::ostringstream out;
  out.precision(17);
  out << "vmst bed for the LAMMPS comparison\n\n" << p.size() << " atoms\n1 atom types\n\n";
  out << model.domain.lo.x() << " " << model.domain.hi.x() << " xlo xhi\n";
  out << model.domain.lo.y() << " " << model.domain.hi.y() << " ylo yhi\n";
  out << 0.0 << " " << std::max(model.domain.hi.z(), 2 * z_top) << " zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2 * p.radius[i];
    const double density = p.mass[i] / (M_PI / 6 * d * d * d);
    out << p.id[i] + 1 << " 1 " << d << " " << density << " " << p.x[i] << " " << p.y[i] << " " << p.z[i] << "\n";
  }
  out << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    out << p.id[i] + 1 << " " << p.vx[i] << " " << p.vy[i] << " " << p.vz[i] << " " << p.wx[i] << " " << p.wy[i]
        << " " << p.wz[i] << "\n";
  return out.str();
}

std::string lammps_input(const LammpsGranular& s, const Model& model, const std::string& data_file, int warmup,
                         int steps) {
  const std::string law = lammps_model(s);
  std::ostringstream in;
  in.precision(9);
  in << "# vmst bench dem: the vmst bed in LAMMPS with the same physics\n"
     << "units si\natom_style sphere\ndimension 3\nboundary p p fm\nnewton off\ncomm_modify vel yes\n"
     << "read_data " << data_file << "\n"
     << "pair_style granular\npair_coeff * * " << law << "\n"
     << "neighbor " << s.skin << " bin\nneigh_modify delay 0 every 1 check yes\n"
     << "timestep " << s.time_step << "\n"
     << "fix integ all nve/sphere\n"
     << "fix floor all wall/gran granular " << law << " zplane 0.0 NULL\n"
     << "fix grav all gravity " << -model.integration.gravity.z() << " vector 0 0 -1\n"
     << "compute contacts all contact/atom\ncompute mean_contacts all reduce ave c_contacts\n"
     << "thermo_style custom step atoms ke c_mean_contacts cpu\nthermo " << std::max(1, steps) << "\n"
     << "run " << warmup << "\nrun " << steps << "\n";
  return in.str();
}

}  // namespace vmst::dem
