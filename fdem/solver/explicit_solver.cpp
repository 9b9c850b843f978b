#include "solver/explicit_solver.h"

#include "core/error.h"
#include "mesh/bodies.h"
#include "mesh/crack_former.h"
#include "mesh/crack_former_3d.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <unordered_map>

namespace fdem::solver
{

double Energies::error() const
{
  const double balance = kinetic + strain + contact + dissipated - external_work - initial;
  // Relative to the energy put in or the largest mechanical energy, but
  // not to less than the round-off scale: in a model at rest every term is
  // round-off, and a ratio of round-off to round-off means nothing.
  const double scale = std::max({external_work + initial, peak, roundoff});
  return scale > 0 ? std::abs(balance) / scale : 0.0;
}

ExplicitSolver::ExplicitSolver(const model::Model& model, int threads)
    : model_(model), threads_(std::max(1, threads))
{
  dim_ = model.mesh.gdim;
  if (dim_ != 2 && dim_ != 3)
    throw InputError(fmt::format("{}: the mesh has dimension {}", model.mesh.source, dim_));
  if (dim_ == 2 && model.mesh.cell_type != mesh::CellType::triangle3)
    throw InputError(fmt::format("{}: 2D meshes must be of 3-node triangles", model.mesh.source));
  x_ = model.mesh.x;
  cells_ = model.mesh.cells;
  if (dim_ == 3)
  {
    cell_offsets_ = model.mesh.offsets();
    cell_types_ = model.mesh.types();
  }
  set_ = element::ElementSet::make(dim_);
  section_ = model.section_of_cell;
  body_ = model.body_of_cell;
  body_.resize(section_.size(), 0);
  node_body_.assign(x_.size() / dim_, 0);
  for (std::int32_t c = 0; c < model.mesh.num_cells(); ++c)
    for (const std::int32_t n : model.mesh.cell(c))
      node_body_[n] = body_[c];
  topology_.init(model, mesh_ref());
  const std::size_t nd = x_.size();
  u_.assign(nd, 0.0);
  v_ = model.initial_velocity;
  v_.resize(nd, 0.0);
  a_.assign(nd, 0.0);
  f_.assign(nd, 0.0);
  loads_ = model.loads;
  load_prev_.assign(loads_.size(), 0.0);
  node_of_model_.resize(x_.size() / dim_);
  std::iota(node_of_model_.begin(), node_of_model_.end(), 0);
  constraints_ = model.constraints;
  react_prev_.assign(constraints_.size(), 0.0);
  slots_.assign(5 * static_cast<std::size_t>(threads_), 0.0);
  dt_user_ = model.time.dt;
  rebuild_mesh_data();
  // Bonds are found once, on the undeformed mesh; topology changes keep them.
  if (!model.interfaces.empty())
  {
    const auto found = bonds_.build(surface(), node_body_, x_, model.interfaces);
    const auto& cracked = bonds_.initially_cracked();
    for (std::size_t k = 0; k < found.size(); ++k)
      if (found[k] == 0)
        throw InputError(fmt::format(
            "{}: interfaces[{}] between bodies '{}' and '{}': no boundary node lies within "
            "tolerance = {:g} mm of the other body's boundary",
            model.file, k, model.bodies[model.interfaces[k].body_a],
            model.bodies[model.interfaces[k].body_b], model.interfaces[k].tolerance));
    for (std::size_t k = 0; k < found.size(); ++k)
      if (!model.interfaces[k].cracked_nodes.empty() && cracked[k] == 0)
        throw InputError(fmt::format("{}: interfaces[{}].initial_crack lies on none of the "
                                     "interface's bonds",
                                     model.file, k));
    bond_omega2_ = bonds_.max_omega_squared(node_masses());
    contact_.set_excluded_nodes(bonds_.bonded_nodes());
    update_stable_step();
  }
  check_initial_step();
  if (dt_user_ > 0 && model.time.check_stability && dt_user_ > stable_.dt)
    throw InputError(fmt::format(
        "{}: time.dt = {:.6g} exceeds the stable limit {:.6g} s (set by element {}, effective "
        "length {:.4g} mm, wave speed {:.4g} mm/s); use dt <= {:.6g} or leave dt out",
        model.time.dt_where.empty() ? model.file : model.time.dt_where, dt_user_, stable_.dt,
        stable_.cell, stable_.length, stable_.wave_speed, stable_.dt));
  choose_dt();

  // Prescribed velocities hold from the start: v_{-1/2} is the prescribed value.
  for (const auto& c : constraints_)
  {
    if (c.kind == model::ConstraintKind::fixed)
      v_[c.dof] = 0;
    else if (c.kind == model::ConstraintKind::velocity)
      v_[c.dof] = c.value * model.functions[c.function](0.0);
  }
  // The round-off scale of the energies: machine epsilon times the strain
  // energy of the whole model at unit strain (largest stiffness entry times
  // volume). Round-off gaps of bonds, round-off forces of a model at rest
  // stay far below it (1e-25 against 1e-8 N mm for a DCB specimen); any
  // real load passes it within a step.
  {
    double ev = 0;
    const auto& secs = model.sections;
    for (std::int32_t c = 0; c < static_cast<std::int32_t>(section_.size()); ++c)
    {
      const auto& sec = secs[section_[c]];
      double e = 0;
      for (const double q : sec.Q)
        e = std::max(e, std::abs(q));
      for (const double q : sec.C)
        e = std::max(e, std::abs(q));
      ev += e * set_->volume(c);
    }
    energy_.roundoff = std::numeric_limits<double>::epsilon() * ev;
  }
  // Bodies that overlap at t = 0 would start with energy stored in their
  // contacts: refuse them (a copy of the contact sets evaluates u = 0, so
  // that their state is untouched).
  if (!contact_.empty())
  {
    std::vector<double> f0(u_.size(), 0.0), u0(u_.size(), 0.0);
    double friction0 = 0, stored0 = 0;
    const auto c = std::make_unique<contact::PenaltyContact>(contact_);
    stored0 += c->add_forces(x_, u0, f0, friction0);
    if (stored0 > energy_.roundoff)
      throw InputError(fmt::format(
          "{}: the bodies overlap at t = 0: their contacts store {:.4g} N mm before anything "
          "moves (the round-off scale is {:.3g} N mm); check the geometry of the bodies in "
          "[[contact]], and that a body in contact with itself is meshed finer than it is thick",
          model.file, stored0, energy_.roundoff));
  }
  // E0: the initial kinetic energy (the model starts undeformed).
  double k0 = 0;
  for (std::size_t i = 0; i < nd; ++i)
    k0 += 0.5 * mass_[i] * v_[i] * v_[i];
  energy_.initial = k0;
  energy_.kinetic = k0;
  energy_.peak = k0;
}

const element::Tri3PlaneStress& ExplicitSolver::elements() const
{
  if (const auto* t = dynamic_cast<const element::Tri3PlaneStress*>(set_.get()))
    return *t;
  throw std::logic_error("ExplicitSolver::elements: the model is 3D (use solids())");
}

const element::Solid3D& ExplicitSolver::solids() const
{
  if (const auto* s = dynamic_cast<const element::Solid3D*>(set_.get()))
    return *s;
  throw std::logic_error("ExplicitSolver::solids: the model is 2D (use elements())");
}

void ExplicitSolver::rebuild_mesh_data()
{
  set_->build({dim_, x_, cells_, cell_offsets_, cell_types_, section_}, model_.sections,
              model_.mesh.source, model_.finite_strain);
  material_ = set_->initial_state();
  const std::size_t nn = x_.size() / dim_;
  std::vector<double> m(nn, 0.0);
  set_->add_lumped_mass(m);
  mass_.resize(dim_ * nn);
  minv_.resize(dim_ * nn);
  for (std::size_t n = 0; n < nn; ++n)
  {
    if (!(m[n] > 0))
      throw InputError(
          fmt::format("{}: node {} at ({:.6g}, {:.6g}{}) has no mass (not part of any element)",
                      model_.mesh.source, n, x_[dim_ * n], x_[dim_ * n + 1],
                      dim_ == 3 ? fmt::format(", {:.6g}", x_[3 * n + 2]) : std::string()));
    for (int d = 0; d < dim_; ++d)
    {
      mass_[dim_ * n + d] = m[n];
      minv_[dim_ * n + d] = 1.0 / m[n];
    }
  }
  for (const auto& c : constraints_)
    minv_[c.dof] = 0.0;
  // Contact: the boundary of the current mesh, the laws of the body pairs.
  if (!model_.contacts.empty())
  {
    const auto nb = static_cast<int>(model_.bodies.size());
    std::vector<contact::ContactLaw> laws;
    std::vector<std::int32_t> pair_law(static_cast<std::size_t>(nb) * nb, -1);
    for (const auto& c : model_.contacts)
    {
      pair_law[c.body_a * nb + c.body_b] = pair_law[c.body_b * nb + c.body_a] =
          static_cast<std::int32_t>(laws.size());
      laws.push_back(c.law);
    }
    std::vector<double> cell_t(section_.size());
    for (std::size_t c = 0; c < cell_t.size(); ++c)
      cell_t[c] = model_.sections[section_[c]].thickness;
    const auto surface = mesh::extract_surface(dim_, cells_, cell_offsets_, cell_types_, cell_t,
                                               static_cast<std::int32_t>(nn));
    // At the start the bodies that touch are found in contact; after a
    // topology change the contacts go on from the current positions.
    contact_.build(surface, node_body_, x_, nb, std::move(laws), std::move(pair_law),
                   step_ > 0 ? std::span<const double>(u_) : std::span<const double>());
  }
  update_stable_step();
  ++mesh_version_;
}

mesh::Surface ExplicitSolver::surface() const
{
  std::vector<double> thickness(section_.size());
  for (std::size_t c = 0; c < thickness.size(); ++c)
    thickness[c] = model_.sections[section_[c]].thickness;
  return mesh::extract_surface(dim_, cells_, cell_offsets_, cell_types_, thickness, num_nodes());
}

std::vector<double> ExplicitSolver::node_masses() const
{
  std::vector<double> m(mass_.size() / dim_);
  for (std::size_t n = 0; n < m.size(); ++n)
    m[n] = mass_[dim_ * n];
  return m;
}

void ExplicitSolver::update_stable_step()
{
  stable_ = set_->stable_time_step(x_);
  // Contact and bond springs stiffen the nodes: omega^2 = omega_e^2 + omega_c^2,
  // contact first, then the bonds.
  element_dt_ = stable_.dt;
  contact_omega2_ = 0;
  auto stiffen = [this](double w2)
  {
    const double we = 2.0 / stable_.dt;
    stable_.dt = 2.0 / std::sqrt(we * we + w2);
    stable_.length = stable_.dt * stable_.wave_speed;
  };
  if (!contact_.empty())
    stiffen(contact_omega2_ = contact_.max_omega_squared(node_masses()));
  if (bond_omega2_ > 0)
    stiffen(bond_omega2_);
}

void ExplicitSolver::check_initial_step() const
{
  const auto& st = stable_;
  const std::string part =
      st.cell >= 0 && static_cast<std::size_t>(st.cell) < section_.size()
          ? fmt::format("element {} of part '{}'", st.cell, model_.sections[section_[st.cell]].name)
          : std::string("no element");
  if (!std::isnormal(st.dt))
  {
    // Which stiffness makes it: an element's own, contact or the bonds.
    if (!std::isnormal(element_dt_))
      throw InputError(fmt::format(
          "{}: the stable time step is {:g} s (zero, subnormal or not finite), set by {} "
          "(effective length {:g} mm, wave speed {:g} mm/s): check the part's material",
          model_.file, st.dt, part, st.length, st.wave_speed));
    const bool by_contact =
        !(std::isfinite(contact_omega2_) &&
          4 / (element_dt_ * element_dt_) + contact_omega2_ < std::numeric_limits<double>::max());
    throw InputError(fmt::format(
        "{}: the stable time step is {:g} s (zero, subnormal or not finite): the {} springs add "
        "omega^2 = {:g} 1/s^2 to the elements' own {:g} s: check {} and the parts' thickness "
        "and density",
        model_.file, st.dt, by_contact ? "contact" : "bond",
        by_contact ? contact_omega2_ : bond_omega2_, element_dt_,
        by_contact ? "the [[contact]] normal_penalty" : "the [[interfaces]] penalty"));
  }
  const double dt = planned_dt();
  double steps = std::ceil(model_.time.end / dt);
  if (model_.time.max_steps > 0)
    steps = std::min(steps, static_cast<double>(model_.time.max_steps));
  if (!(steps <= max_expected_steps))
    throw InputError(fmt::format(
        "{}: time.end = {:g} s needs about {:.3g} steps of dt = {:g} s (stable step set by {}), "
        "more than the limit {:g} steps: check time.end, the material, thickness and penalties "
        "(or set time.max_steps)",
        model_.time.end_where.empty() ? model_.file : model_.time.end_where, model_.time.end, steps,
        dt, part, max_expected_steps));
}

double ExplicitSolver::planned_dt() const
{
  return dt_user_ > 0 ? std::min(dt_user_, model_.time.check_stability ? stable_.dt : dt_user_)
                      : model_.time.safety_factor * stable_.dt;
}

void ExplicitSolver::choose_dt()
{
  dt_ = planned_dt();
}

void ExplicitSolver::velocity_at_station(std::span<double> out) const
{
  // v_n = v_{n+1/2} - dtbar_n / 2 * a_n (eqs 10, 11).
  for (std::size_t i = 0; i < v_.size(); ++i)
    out[i] = v_[i] - 0.5 * dtbar_ * a_[i];
}

void ExplicitSolver::displacement_at_station(std::span<double> out) const
{
  for (std::size_t i = 0; i < u_.size(); ++i)
    out[i] = u_[i] - dt_prev_ * v_[i];
}

void ExplicitSolver::step(double t_stop)
{
  const auto& model = model_;
  double dt = dt_;
  if (t_stop > t_ && t_ + dt > t_stop)
    dt = t_stop - t_;
  const bool first = step_ == 0;
  const double dt_old = first ? 0.0 : dt_prev_; // dt_{n-1}
  const double dtbar = first ? 0.5 * dt : 0.5 * (dt_old + dt);
  const double w = first ? 0.0 : 0.5; // v_n = v_{n-1/2} + w (v_{n+1/2} - v_{n-1/2})
  const double alpha = model.mass_damping;
  const double tn = t_;
  const std::size_t nd = u_.size();
  std::fill(slots_.begin(), slots_.end(), 0.0);
  double k_correction = 0, friction = 0, fracture = 0;
  const std::span<double> s_strain(slots_.data(), threads_);
  double* s_kin = slots_.data() + threads_;
  double* s_diss = slots_.data() + 2 * threads_;
  const std::span<double> s_plastic(slots_.data() + 3 * threads_, threads_);
  const std::span<double> s_release(slots_.data() + 4 * threads_, threads_);

#pragma omp parallel num_threads(threads_) if (threads_ > 1)
  {
    // Internal forces and the strain energy at u_n (per-thread slots).
    set_->add_internal_forces(material_, u_, f_, true, s_strain, s_plastic, s_release);

#pragma omp single
    {
      // Loads and prescribed motions: sparse, serial. Work by the trapezoidal
      // rule in u: W += 1/2 (u_n - u_{n-1}) (F_{n-1} + F_n).
      double work = 0;
      // Penalty energy stored in contacts and bonds; their losses are dissipated.
      double stored = 0;
      if (!contact_.empty())
        stored += contact_.add_forces(x_, u_, f_, friction);
      if (!bonds_.empty())
        stored += bonds_.add_forces(x_, u_, f_, fracture);
      energy_.contact = stored;
      if (first)
      {
        // E0 holds the energy the contacts and bonds store in the initial
        // state (round-off gaps of bonds between non-matching meshes, or
        // bodies that start pressed together).
        energy_.initial += stored;
        energy_.peak = std::max(energy_.peak, energy_.initial);
      }
      for (std::size_t i = 0; i < loads_.size(); ++i)
      {
        const auto& l = loads_[i];
        const double F = l.value * model.functions[l.function](tn);
        f_[l.dof] -= F;
        work += 0.5 * dt_old * v_[l.dof] * (load_prev_[i] + F);
        load_prev_[i] = F;
      }
      for (std::size_t i = 0; i < constraints_.size(); ++i)
      {
        const auto& c = constraints_[i];
        const double vo = v_[c.dof];
        double vn = 0;
        if (c.kind == model::ConstraintKind::velocity)
          vn = c.value * model.functions[c.function](tn + 0.5 * dt);
        else if (c.kind == model::ConstraintKind::displacement)
          vn = (c.value * model.functions[c.function](tn + dt) - u_[c.dof]) / dt;
        const double acc = (vn - vo) / dtbar;
        const double m = mass_[c.dof];
        const double reaction = m * acc + f_[c.dof]; // f_ holds f_int - f_ext
        work += 0.5 * dt_old * vo * (react_prev_[i] + reaction);
        react_prev_[i] = reaction;
        const double vm = vo + w * (vn - vo);
        k_correction += 0.5 * m * (vm * vm - vn * vn);
        v_[c.dof] = vn;
        a_[c.dof] = acc;
      }
      energy_.external_work += work;
    }

    // Each thread updates its own contiguous range of dofs (whole cache
    // lines); the loop vectorises, and no barrier is needed after it.
    const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
    double kin = 0, diss = 0;
    const double* __restrict minv = minv_.data();
    const double* __restrict mass = mass_.data();
    double* __restrict f = f_.data();
    double* __restrict v = v_.data();
    double* __restrict u = u_.data();
    double* __restrict a = a_.data();
    const auto nd_i = static_cast<std::int64_t>(nd);
    const std::int64_t chunk = (nd_i / nt + 8) / 8 * 8;
    const std::int64_t i0 = std::min(nd_i, tid * chunk), i1 = std::min(nd_i, i0 + chunk);
    if (alpha > 0)
    {
#pragma omp simd reduction(+ : kin, diss)
      for (std::int64_t i = i0; i < i1; ++i)
      {
        const double vo = v[i];
        const double al = minv[i] != 0 ? alpha : 0.0;
        const double acc = -f[i] * minv[i] - al * vo;
        const double vn = vo + dtbar * acc;
        a[i] = minv[i] != 0 ? acc : a[i];
        const double vm = vo + w * (vn - vo);
        kin += 0.5 * mass[i] * vm * vm;
        diss += dtbar * al * mass[i] * vo * vm;
        v[i] = vn;
        u[i] += dt * vn;
        f[i] = 0;
      }
    }
    else
    {
#pragma omp simd reduction(+ : kin)
      for (std::int64_t i = i0; i < i1; ++i)
      {
        const double vo = v[i];
        const double acc = -f[i] * minv[i];
        const double vn = vo + dtbar * acc;
        a[i] = minv[i] != 0 ? acc : a[i];
        const double vm = vo + w * (vn - vo);
        kin += 0.5 * mass[i] * vm * vm;
        v[i] = vn;
        u[i] += dt * vn;
        f[i] = 0;
      }
    }
    s_kin[tid] = kin;
    s_diss[tid] = diss;
  }

  double strain = 0, kin = k_correction, diss = 0, plastic = 0, release = 0;
  for (int t = 0; t < threads_; ++t)
    strain += s_strain[t], kin += s_kin[t], diss += s_diss[t], plastic += s_plastic[t],
        release += s_release[t];
  energy_.strain = strain;
  energy_.kinetic = kin;
  energy_.damping += diss;
  energy_.friction += friction;
  energy_.fracture += fracture;
  energy_.plastic += plastic;
  energy_.abrupt_release += release;
  energy_.dissipated += diss + friction + fracture + plastic + release;
  energy_.peak = std::max(energy_.peak, kin + strain + energy_.contact);
  station_time_ = tn;
  station_step_ = step_;
  dtbar_ = dtbar;
  dt_prev_ = dt;
  t_ = tn + dt;
  ++step_;
  if (topology_.forms_cracks())
    form_cracks();
}

void ExplicitSolver::split_cell_at_centroid(std::int32_t c)
{
  if (c < 0 || c >= static_cast<std::int32_t>(section_.size()))
    throw std::out_of_range(fmt::format("split_cell_at_centroid: no cell {}", c));
  if (dim_ != 2)
    throw std::logic_error("split_cell_at_centroid: 2D meshes only");
  const std::int32_t n0 = cells_[3 * c], n1 = cells_[3 * c + 1], n2 = cells_[3 * c + 2];
  const auto nn = static_cast<std::int32_t>(x_.size() / 2);
  const double ke_before = [&]
  {
    double k = 0;
    for (auto n : {n0, n1, n2})
      for (int d = 0; d < 2; ++d)
        k += 0.5 * mass_[2 * n + d] * v_[2 * n + d] * v_[2 * n + d];
    return k;
  }();
  for (int d = 0; d < 2; ++d)
  {
    x_.push_back((x_[2 * n0 + d] + x_[2 * n1 + d] + x_[2 * n2 + d]) / 3.0);
    u_.push_back((u_[2 * n0 + d] + u_[2 * n1 + d] + u_[2 * n2 + d]) / 3.0);
    v_.push_back((v_[2 * n0 + d] + v_[2 * n1 + d] + v_[2 * n2 + d]) / 3.0);
    a_.push_back((a_[2 * n0 + d] + a_[2 * n1 + d] + a_[2 * n2 + d]) / 3.0);
    f_.push_back(0.0);
  }
  const std::int32_t s = section_[c];
  topology_.split_at_centroid(c);
  cells_[3 * c + 2] = nn; // (n0, n1, new)
  cells_.insert(cells_.end(), {n1, n2, nn, n2, n0, nn});
  section_.insert(section_.end(), {s, s});
  body_.insert(body_.end(), {body_[c], body_[c]});
  node_body_.push_back(body_[c]);
  const auto old_state = material_;
  rebuild_mesh_data();
  {
    // The three children keep the parent's failure state.
    std::vector<std::int32_t> parent(section_.size());
    std::iota(parent.begin(), parent.end(), 0);
    parent[parent.size() - 2] = parent[parent.size() - 1] = c;
    set_->inherit_failure_state(material_, old_state, parent);
  }
  choose_dt();
  double ke_after = 0;
  for (auto n : {n0, n1, n2, nn})
    for (int d = 0; d < 2; ++d)
      ke_after += 0.5 * mass_[2 * n + d] * v_[2 * n + d] * v_[2 * n + d];
  energy_.topology += ke_before - ke_after;
  energy_.dissipated += ke_before - ke_after;
}

double ExplicitSolver::nodal_kinetic_energy() const
{
  double k = 0;
  for (std::size_t i = 0; i < v_.size(); ++i)
    k += 0.5 * mass_[i] * v_[i] * v_[i];
  return k;
}

void ExplicitSolver::form_cracks()
{
  const auto plan = topology_.plan(*set_, material_, section_, u_, mesh_version_);
  if (!plan.empty())
    form_cracks(plan);
}

void ExplicitSolver::form_cracks(std::span<const mesh::CrackRequest> requests,
                                 mesh::CrackMethod method)
{
  if (method == mesh::CrackMethod::none || requests.empty())
    return;
  CrackPlan plan;
  (method == mesh::CrackMethod::split ? plan.split : plan.separate)
      .assign(requests.begin(), requests.end());
  form_cracks(plan);
}

void ExplicitSolver::form_cracks(const CrackPlan& plan)
{
  const double ke_before = nodal_kinetic_energy();
  // The failure state of the old cells, for the new ones to inherit.
  const element::MaterialState old_state = material_;
  const auto change = topology_.change(mesh_ref(), plan, mesh_version_);
  if (!change)
    return; // every request deferred: the mesh is unchanged
  apply_topology_change(*change);
  set_->inherit_failure_state(material_, old_state, change->cell_parent);
  std::vector<std::uint8_t> failed;
  if (set_->has_failure())
  {
    std::vector<double> soft(section_.size()), fail(soft.size()), mode(soft.size());
    set_->cell_failure(material_, soft, fail, mode);
    failed.assign(fail.begin(), fail.end());
  }
  // A failed cell whose crack is open becomes elastic again, stress-free
  // at this instant: the crack carries the opening.
  for (const std::int32_t c : topology_.opened(mesh_ref(), *change, failed))
    set_->set_cracked(material_, c, u_);
  const double ke_after = nodal_kinetic_energy();
  energy_.topology += ke_before - ke_after;
  energy_.dissipated += ke_before - ke_after;
  // Appended nodes and cells spoil the locality of the element loop:
  // renumber once they make up 2% of the mesh (a pure permutation).
  if (dim_ == 2 && topology_.wants_renumber(static_cast<std::int32_t>(section_.size())))
    renumber_for_locality();
  check_inversion();
}

void ExplicitSolver::check_inversion()
{
  std::int32_t bad = -1;
  const double J = set_->min_jacobian(u_, &bad);
  if (J > 0 || !topology_failure_.empty())
    return;
  // The centroid: the mean of its nodes.
  const std::int32_t b0 = dim_ == 3 ? cell_offsets_[bad] : 3 * bad;
  const std::int32_t k = dim_ == 3 ? cell_offsets_[bad + 1] - b0 : 3;
  std::string xc;
  for (int d = 0; d < dim_; ++d)
  {
    double s = 0;
    for (std::int32_t i = b0; i < b0 + k; ++i)
      s += x_[dim_ * static_cast<std::size_t>(cells_[i]) + d];
    xc += fmt::format("{}{:.6g}", d ? ", " : "", s / k);
  }
  topology_failure_ = fmt::format("element {} (centroid ({})) is inverted (det F = {:.3g}) after "
                                  "cracks were formed at t = {:.6g} s",
                                  bad, xc, J, t_);
}

void ExplicitSolver::apply_topology_change(const mesh::TopologyChange& change)
{
  const std::int32_t old_nodes = change.num_old_nodes;
  // Arrays grow by exactly what the change adds (no doubling of capacity:
  // a change costs O(N) anyway).
  for (auto* v : {&x_, &u_, &v_, &a_, &f_})
    v->reserve(dim_ * (static_cast<std::size_t>(old_nodes) + change.new_nodes.size()));
  x_.shrink_to_fit();
  cells_.shrink_to_fit();
  node_body_.reserve(static_cast<std::size_t>(old_nodes) + change.new_nodes.size());
  // Constraints by dof, to give them to the new nodes.
  std::unordered_map<std::int32_t, std::int32_t> constraint_of;
  for (std::size_t i = 0; i < constraints_.size(); ++i)
    constraint_of.try_emplace(constraints_[i].dof, static_cast<std::int32_t>(i));
  for (std::size_t k = 0; k < change.new_nodes.size(); ++k)
  {
    const auto& r = change.new_nodes[k];
    const auto n = static_cast<std::int32_t>(old_nodes + k);
    const double t = r.t;
    for (int d = 0; d < dim_; ++d)
    {
      const std::size_t ia = dim_ * static_cast<std::size_t>(r.a) + d,
                        ib = dim_ * static_cast<std::size_t>(r.b) + d;
      u_.push_back((1 - t) * u_[ia] + t * u_[ib]);
      v_.push_back((1 - t) * v_[ia] + t * v_[ib]);
      a_.push_back((1 - t) * a_[ia] + t * a_[ib]);
      f_.push_back(0.0);
      // A copy keeps its node's constraint; a node inserted in an edge gets
      // one when both ends have the same kind (value interpolated).
      const auto ca = constraint_of.find(static_cast<std::int32_t>(ia));
      const auto cb = constraint_of.find(static_cast<std::int32_t>(ib));
      if (ca == constraint_of.end() || cb == constraint_of.end())
        continue;
      const auto& A = constraints_[ca->second];
      const auto& B = constraints_[cb->second];
      if (A.kind != B.kind || A.function != B.function)
        continue;
      model::DofConstraint c = A;
      c.dof = dim_ * n + d;
      c.value = (1 - t) * A.value + t * B.value;
      if (A.reaction_group != B.reaction_group)
        c.reaction_group = -1;
      constraint_of.try_emplace(c.dof, static_cast<std::int32_t>(constraints_.size()));
      constraints_.push_back(std::move(c));
      react_prev_.push_back(0.0);
    }
    node_body_.push_back(node_body_[r.a]);
  }
  const std::size_t ncell = change.cell_parent.size();
  std::vector<std::int32_t> sec(ncell), body(ncell);
  for (std::size_t c = 0; c < ncell; ++c)
    sec[c] = section_[change.cell_parent[c]], body[c] = body_[change.cell_parent[c]];
  section_ = std::move(sec);
  body_ = std::move(body);
  rebuild_mesh_data();
  if (!bonds_.empty())
  {
    bonds_.remap(surface(), x_, old_nodes, change.new_nodes);
    contact_.set_excluded_nodes(bonds_.bonded_nodes());
    bond_omega2_ = bonds_.max_omega_squared(node_masses());
    update_stable_step();
  }
  // Prescribed velocities of the new constrained dofs hold at once.
  for (std::size_t i = 0; i < constraints_.size(); ++i)
    if (constraints_[i].dof >= dim_ * old_nodes &&
        constraints_[i].kind == model::ConstraintKind::fixed)
      v_[constraints_[i].dof] = 0;
  topology_.count_fragments(mesh_ref());
  choose_dt();
}

void ExplicitSolver::renumber_for_locality()
{
  if (dim_ != 2)
    throw std::logic_error("renumber_for_locality: 2D meshes only");
  const auto lo = mesh::locality_order(x_, 2, cells_, 3);
  const auto& order = lo.order;
  const auto& nn_of = lo.new_node;
  const std::size_t nn = x_.size() / 2, nc = section_.size();
  auto per_dof = [&](std::vector<double>& v)
  {
    std::vector<double> w(v.size());
    for (std::size_t n = 0; n < nn; ++n)
      for (int d = 0; d < 2; ++d)
        w[2 * static_cast<std::size_t>(nn_of[n]) + d] = v[2 * n + d];
    v.swap(w);
  };
  per_dof(x_), per_dof(u_), per_dof(v_), per_dof(a_);
  std::fill(f_.begin(), f_.end(), 0.0);
  {
    std::vector<std::int32_t> nb(nn);
    for (std::size_t n = 0; n < nn; ++n)
      nb[nn_of[n]] = node_body_[n];
    node_body_.swap(nb);
  }
  auto per_cell = [&](auto& v)
  {
    auto w = v;
    for (std::size_t i = 0; i < nc; ++i)
      w[i] = v[order[i]];
    v.swap(w);
  };
  per_cell(section_), per_cell(body_);
  topology_.renumbered(order);
  {
    std::vector<std::int32_t> cells(cells_.size());
    for (std::size_t i = 0; i < nc; ++i)
      for (int k = 0; k < 3; ++k)
        cells[3 * i + k] = nn_of[cells_[3 * static_cast<std::size_t>(order[i]) + k]];
    cells_.swap(cells);
  }
  auto dof = [&](std::int32_t d) { return 2 * nn_of[d / 2] + d % 2; };
  for (auto& c : constraints_)
    c.dof = dof(c.dof);
  for (auto& l : loads_)
    l.dof = dof(l.dof);
  for (auto& n : node_of_model_)
    n = nn_of[n];
  contact_.renumber_nodes(nn_of);
  bonds_.renumber_nodes(nn_of);
  const auto old_state = material_;
  rebuild_mesh_data();
  set_->inherit_failure_state(material_, old_state, order);
  if (!bonds_.empty())
  {
    contact_.set_excluded_nodes(bonds_.bonded_nodes());
    update_stable_step();
  }
  topology_.count_fragments(mesh_ref());
  choose_dt();
}

std::array<double, 3> ExplicitSolver::momentum() const
{
  std::array<double, 3> p{0, 0, 0};
  for (std::size_t i = 0; i < v_.size(); ++i)
    p[i % dim_] += mass_[i] * v_[i];
  return p;
}

double ExplicitSolver::total_mass() const
{
  double m = 0;
  for (std::size_t i = 0; i < mass_.size(); i += dim_)
    m += mass_[i];
  return m;
}

std::size_t ExplicitSolver::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return bonds_.memory_bytes() + contact_.memory_bytes() + b(body_) + b(node_body_) + b(x_) +
         b(cells_) + b(section_) + b(u_) + b(v_) + b(a_) + b(f_) + b(mass_) + b(minv_) +
         b(load_prev_) + b(react_prev_) + b(slots_) + b(cell_offsets_) + b(cell_types_) +
         set_->memory_bytes() + topology_.memory_bytes() + material_.memory_bytes();
}

} // namespace fdem::solver
