#include "engine/output.h"

#include <nlohmann/json.hpp>

#include "io/trajectory_writer.h"

namespace seedsim {

std::string parameters_json(const World& w) {
  nlohmann::ordered_json j;
  j["contact_mode"] = to_string(w.config().mode);
  j["time_step_s"] = w.dt();
  j["rayleigh_time_step_s"] = w.rayleigh_time_step();
  j["gravity_m_s2"] = {w.config().gravity.x(), w.config().gravity.y(), w.config().gravity.z()};
  j["broadphase_padding_fraction_of_min_radius"] = w.config().broadphase_padding;
  // The choices made where the sources disagree (callbacks/laws/*.h says why).
  j["law_choices"] = {
      {"eepa_k1", "(4/3) E* R*^(2-n)"},
      {"eepa_contact_radius", "a = sqrt(2 R* delta_p)"},
      {"eepa_adhesion_cap", "F_a <= k2 delta_p^n / 2, delta_min = 2^(-1/n) delta_p"},
      {"eepa_adhesive_reload", "new k2 line through the current point, k_adh frozen"},
      {"normal_damping", "c_n = -p beta sqrt(m* k_tangent), p = 2 sqrt(5/6) (n != 1) or 2"},
      {"tensile_damping_force", "kept (not clipped); contact ends at zero overlap"},
      {"coulomb_limit",
       "mu_s times the spring force; EEPA |f_hys + k_adh d^chi - f0|, 0 on the adhesive branch"},
      {"tangential_stiffness",
       "HM: 8 G* sqrt(R* delta); EEPA: m_t times that (n != 1) or m_t k1 (n = 1)"},
      {"rolling_constant_torque",
       "EDEM standard: -mu_r |f_spring| R_i omega_i/|omega_i|, no-reversal clip"},
      {"rolling_epsd", "Ai et al. 2011 type C, k_r = 2.25 k_n mu_r^2 R*^2, k_n tangent stiffness"},
      {"rolling_relative_cdt",
       "LIGGGHTS cdt: -mu_r |f_spring| R* w_r/|w_r|, w_r = omega_i - omega_j without torsion, "
       "equal and opposite, no clip"},
  };
  for (std::size_t t = 0; t < w.type_count(); ++t) {
    const law::Material& m = w.material(static_cast<int>(t));
    j["types"][w.type_names()[t]] = {{"density_kg_m3", m.density},
                                     {"shear_modulus_Pa", m.shear_modulus},
                                     {"poisson_ratio", m.poisson_ratio},
                                     {"rigid", m.rigid}};
  }
  for (std::size_t a = 0; a < w.type_count(); ++a) {
    for (std::size_t b = a; b < w.type_count(); ++b) {
      if (!w.has_interaction(static_cast<int>(a), static_cast<int>(b))) continue;
      const law::Interaction& p = w.pair_law(static_cast<int>(a), static_cast<int>(b)).p;
      j["interactions"][w.type_names()[a] + "_" + w.type_names()[b]] = {
          {"normal_model", law::to_string(p.normal)},
          {"restitution", p.restitution},
          {"static_friction", p.static_friction},
          {"rolling_friction", p.rolling_friction},
          {"rolling_model", law::to_string(p.rolling)},
          {"rolling_damping_ratio", p.rolling_damping_ratio},
          {"pull_off_force_N", p.pull_off_force},
          {"surface_energy_J_m2", p.surface_energy},
          {"plasticity_ratio", p.plasticity_ratio},
          {"slope_exponent", p.slope_exponent},
          {"tensile_exponent", p.tensile_exponent},
          {"tangential_multiplier", p.tangential_multiplier},
          {"k1_direct", p.k1_direct},
          {"k_adh_direct", p.k_adh_direct},
          {"tangential_spring", law::to_string(p.tangential_spring)}};
    }
  }
  return j.dump(2);
}

namespace {
io::BodyTable body_table(const World& w) {
  io::BodyTable t;
  for (std::size_t b = 0; b < w.body_count(); ++b) {
    const int ib = static_cast<int>(b);
    t.type.push_back(w.body_type(ib));
    t.mass.push_back(w.mass(ib));
    double bound = 0.0;
    for (std::size_t s = w.first_sphere(ib); s < w.first_sphere(ib) + w.sphere_count(ib); ++s) {
      bound = std::max(bound, (w.sphere_position(s) - w.position(ib)).norm() + w.sphere_radius(s));
    }
    t.bounding_radius.push_back(bound);
  }
  for (std::size_t s = 0; s < w.sphere_count(); ++s) {
    t.sphere_body.push_back(w.sphere_body(s));
    t.sphere_radius.push_back(w.sphere_radius(s));
  }
  return t;
}
}  // namespace

RunWriter::RunWriter(const std::filesystem::path& h5, const World& w, bool write_contacts,
                     bool append)
    : contacts_(write_contacts) {
  io::TrajectoryWriter::Options o;
  o.write_contacts = write_contacts;
  o.append = append;
  writer_ = std::make_unique<io::TrajectoryWriter>(h5, body_table(w), o);
  writer_->set_attribute("code", "seedsim");
  writer_->set_attribute("code_version", SEEDSIM_VERSION);
  writer_->set_attribute("time_step_s", w.dt());
  writer_->set_attribute("contact_mode", to_string(w.config().mode));
  writer_->set_parameters_json(parameters_json(w));
}

RunWriter::~RunWriter() = default;

void RunWriter::write_frame(const World& w) {
  const std::size_t n = w.body_count(), m = w.sphere_count();
  std::vector<double> x(3 * n), q(4 * n), v(3 * n), om(3 * n), s(3 * m);
  for (std::size_t b = 0; b < n; ++b) {
    const int ib = static_cast<int>(b);
    for (int k = 0; k < 3; ++k) {
      x[3 * b + k] = w.position(ib)[k];
      v[3 * b + k] = w.velocity(ib)[k];
      om[3 * b + k] = w.angular_velocity(ib)[k];
    }
    const Quat& o = w.orientation(ib);
    q[4 * b] = o.w();
    q[4 * b + 1] = o.x();
    q[4 * b + 2] = o.y();
    q[4 * b + 3] = o.z();
  }
  for (std::size_t k = 0; k < m; ++k)
    for (int d = 0; d < 3; ++d) s[3 * k + d] = w.sphere_position(k)[d];
  std::vector<io::ContactRecord> contacts;
  if (contacts_) {
    for (const ContactRecord& c : w.contacts()) {
      io::ContactRecord r;
      r.body_i = c.key.body_a;
      r.child_i = c.key.child_a;
      r.body_j = c.key.body_b;
      r.child_j = c.key.child_b;
      const Vec3 fn = c.force.dot(c.normal) * c.normal;
      const Vec3 ft = c.force - fn;
      for (int d = 0; d < 3; ++d) {
        r.point[d] = c.point[d];
        r.normal_force[d] = fn[d];
        r.tangential_force[d] = ft[d];
      }
      r.overlap = c.overlap;
      r.branch = static_cast<int>(c.branch);
      contacts.push_back(r);
    }
  }
  io::FrameView f;
  f.time = w.time();
  f.step = w.step_count();
  f.positions = x;
  f.orientations = q;
  f.velocities = v;
  f.angular_velocities = om;
  f.sphere_positions = s;
  f.contacts = contacts;
  const EnergyTally e = w.energy();
  f.scalars = {{"kinetic_energy_J", e.kinetic},
               {"potential_energy_J", e.potential},
               {"stored_normal_J", e.stored_normal},
               {"stored_tangential_J", e.stored_tangential},
               {"stored_rolling_J", e.stored_rolling},
               {"dissipated_normal_damping_J", e.normal_damping},
               {"dissipated_tangential_damping_J", e.tangential_damping},
               {"dissipated_sliding_J", e.sliding},
               {"dissipated_rolling_J", e.rolling},
               {"dissipated_hysteresis_J", e.hysteresis},
               {"boundary_work_J", e.boundary_work},
               {"contacts", static_cast<double>(w.contact_count())}};
  writer_->append_frame(f);
}

std::int64_t RunWriter::frames() const {
  return writer_->frames_written();
}
void RunWriter::close() {
  writer_->close();
}

}  // namespace seedsim
