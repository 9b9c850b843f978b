#include "solver/explicit_solver.h"

#include "core/error.h"
#include "mesh/bodies.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace fdem::solver
{

double Energies::error() const
{
  const double balance = kinetic + strain + contact + dissipated - external_work - initial;
  const double scale = std::max({external_work + initial, peak, 1e-300});
  return std::abs(balance) / scale;
}

ExplicitSolver::ExplicitSolver(const model::Model& model, int threads)
    : model_(model), threads_(std::max(1, threads))
{
  x_ = model.mesh.x;
  cells_ = model.mesh.cells;
  section_ = model.section_of_cell;
  body_ = model.body_of_cell;
  body_.resize(section_.size(), 0);
  node_body_.assign(x_.size() / 2, 0);
  for (std::size_t c = 0; c < body_.size(); ++c)
    for (int k = 0; k < 3; ++k)
      node_body_[cells_[3 * c + k]] = body_[c];
  const std::size_t nd = x_.size();
  u_.assign(nd, 0.0);
  v_ = model.initial_velocity;
  v_.resize(nd, 0.0);
  a_.assign(nd, 0.0);
  f_.assign(nd, 0.0);
  load_prev_.assign(model.loads.size(), 0.0);
  react_prev_.assign(model.constraints.size(), 0.0);
  slots_.assign(4 * static_cast<std::size_t>(threads_), 0.0);
  dt_user_ = model.time.dt;
  rebuild_mesh_data();
  // Bonds are found once, on the undeformed mesh; topology changes keep them.
  if (!model.interfaces.empty())
  {
    const auto boundary = mesh::extract_boundary(cells_, static_cast<std::int32_t>(x_.size() / 2));
    std::vector<double> seg_t(boundary.segment_cell.size());
    for (std::size_t s = 0; s < seg_t.size(); ++s)
      seg_t[s] = model.sections[section_[boundary.segment_cell[s]]].thickness;
    const auto found = bonds_.build(boundary, node_body_, seg_t, x_, model.interfaces);
    for (std::size_t k = 0; k < found.size(); ++k)
      if (found[k] == 0)
        throw InputError(fmt::format(
            "{}: interfaces[{}] between bodies '{}' and '{}': no boundary node lies within "
            "tolerance = {:g} mm of the other body's boundary",
            model.file, k, model.bodies[model.interfaces[k].body_a],
            model.bodies[model.interfaces[k].body_b], model.interfaces[k].tolerance));
    for (std::size_t k = 0; k < found.size(); ++k)
      if (!model.interfaces[k].cracked_nodes.empty() && bonds_.initially_cracked()[k] == 0)
        throw InputError(fmt::format("{}: interfaces[{}].initial_crack lies on none of the "
                                     "interface's bonds",
                                     model.file, k));
    bond_omega2_ = bonds_.max_omega_squared(node_masses());
    update_stable_step();
    contact_.set_excluded_nodes(bonds_.bonded_nodes());
  }
  if (dt_user_ > 0 && model.time.check_stability && dt_user_ > stable_.dt)
    throw InputError(fmt::format(
        "{}: time.dt = {:.6g} exceeds the stable limit {:.6g} s (set by element {}, effective "
        "length {:.4g} mm, wave speed {:.4g} mm/s); use dt <= {:.6g} or leave dt out",
        model.time.dt_where.empty() ? model.file : model.time.dt_where, dt_user_, stable_.dt,
        stable_.cell, stable_.length, stable_.wave_speed, stable_.dt));
  choose_dt();

  // Prescribed velocities hold from the start: v_{-1/2} is the prescribed value.
  for (const auto& c : model.constraints)
  {
    if (c.kind == model::ConstraintKind::fixed)
      v_[c.dof] = 0;
    else if (c.kind == model::ConstraintKind::velocity)
      v_[c.dof] = c.value * model.functions[c.function](0.0);
  }
  // E0: the initial kinetic energy (the model starts undeformed).
  double k0 = 0;
  for (std::size_t i = 0; i < nd; ++i)
    k0 += 0.5 * mass_[i] * v_[i] * v_[i];
  energy_.initial = k0;
  energy_.kinetic = k0;
  energy_.peak = k0;
}

void ExplicitSolver::rebuild_mesh_data()
{
  elements_.build(x_, cells_, section_, model_.sections, model_.mesh.source, model_.finite_strain);
  const std::size_t nn = x_.size() / 2;
  std::vector<double> m(nn, 0.0);
  elements_.add_lumped_mass(m);
  mass_.resize(2 * nn);
  minv_.resize(2 * nn);
  for (std::size_t n = 0; n < nn; ++n)
  {
    if (!(m[n] > 0))
      throw InputError(fmt::format("{}: node {} at ({:.6g}, {:.6g}) has no mass (not part of any "
                                   "element)",
                                   model_.mesh.source, n, x_[2 * n], x_[2 * n + 1]));
    mass_[2 * n] = mass_[2 * n + 1] = m[n];
    minv_[2 * n] = minv_[2 * n + 1] = 1.0 / m[n];
  }
  for (const auto& c : model_.constraints)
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
    const auto boundary = mesh::extract_boundary(cells_, static_cast<std::int32_t>(nn));
    std::vector<double> seg_t(boundary.segment_cell.size());
    for (std::size_t s = 0; s < seg_t.size(); ++s)
      seg_t[s] = model_.sections[section_[boundary.segment_cell[s]]].thickness;
    contact_.build(boundary, node_body_, seg_t, x_, nb, std::move(laws), std::move(pair_law));
  }
  update_stable_step();
  ++mesh_version_;
}

std::vector<double> ExplicitSolver::node_masses() const
{
  std::vector<double> m(mass_.size() / 2);
  for (std::size_t n = 0; n < m.size(); ++n)
    m[n] = mass_[2 * n];
  return m;
}

void ExplicitSolver::update_stable_step()
{
  stable_ = elements_.stable_time_step(x_);
  // Contact and bond springs stiffen the nodes: omega^2 = omega_e^2 + omega_c^2,
  // contact first, then the bonds.
  auto stiffen = [this](double w2)
  {
    const double we = 2.0 / stable_.dt;
    stable_.dt = 2.0 / std::sqrt(we * we + w2);
    stable_.length = stable_.dt * stable_.wave_speed;
  };
  if (!contact_.empty())
    stiffen(contact_.max_omega_squared(node_masses()));
  if (bond_omega2_ > 0)
    stiffen(bond_omega2_);
}

void ExplicitSolver::choose_dt()
{
  dt_ = dt_user_ > 0 ? std::min(dt_user_, model_.time.check_stability ? stable_.dt : dt_user_)
                     : model_.time.safety_factor * stable_.dt;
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

#pragma omp parallel num_threads(threads_) if (threads_ > 1)
  {
    // Internal forces and the strain energy at u_n (per-thread slots).
    elements_.add_internal_forces(u_, f_, true, s_strain, s_plastic);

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
      for (std::size_t i = 0; i < model.loads.size(); ++i)
      {
        const auto& l = model.loads[i];
        const double F = l.value * model.functions[l.function](tn);
        f_[l.dof] -= F;
        work += 0.5 * dt_old * v_[l.dof] * (load_prev_[i] + F);
        load_prev_[i] = F;
      }
      for (std::size_t i = 0; i < model.constraints.size(); ++i)
      {
        const auto& c = model.constraints[i];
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

  double strain = 0, kin = k_correction, diss = 0, plastic = 0;
  for (int t = 0; t < threads_; ++t)
    strain += s_strain[t], kin += s_kin[t], diss += s_diss[t], plastic += s_plastic[t];
  energy_.strain = strain;
  energy_.kinetic = kin;
  energy_.damping += diss;
  energy_.friction += friction;
  energy_.fracture += fracture;
  energy_.plastic += plastic;
  energy_.dissipated += diss + friction + fracture + plastic;
  energy_.peak = std::max(energy_.peak, kin + strain);
  station_time_ = tn;
  station_step_ = step_;
  dtbar_ = dtbar;
  dt_prev_ = dt;
  t_ = tn + dt;
  ++step_;
}

void ExplicitSolver::split_cell_at_centroid(std::int32_t c)
{
  if (c < 0 || c >= static_cast<std::int32_t>(section_.size()))
    throw std::out_of_range(fmt::format("split_cell_at_centroid: no cell {}", c));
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
  cells_[3 * c + 2] = nn; // (n0, n1, new)
  cells_.insert(cells_.end(), {n1, n2, nn, n2, n0, nn});
  section_.insert(section_.end(), {s, s});
  body_.insert(body_.end(), {body_[c], body_[c]});
  node_body_.push_back(body_[c]);
  const auto old_state = elements_.failure_state();
  rebuild_mesh_data();
  {
    // The three children keep the parent's failure state.
    std::vector<std::int32_t> parent(section_.size());
    std::iota(parent.begin(), parent.end(), 0);
    parent[parent.size() - 2] = parent[parent.size() - 1] = c;
    elements_.inherit_failure_state(old_state, parent);
  }
  choose_dt();
  double ke_after = 0;
  for (auto n : {n0, n1, n2, nn})
    for (int d = 0; d < 2; ++d)
      ke_after += 0.5 * mass_[2 * n + d] * v_[2 * n + d] * v_[2 * n + d];
  energy_.topology += ke_before - ke_after;
  energy_.dissipated += ke_before - ke_after;
}

std::array<double, 2> ExplicitSolver::momentum() const
{
  std::array<double, 2> p{0, 0};
  for (std::size_t i = 0; i < v_.size(); ++i)
    p[i % 2] += mass_[i] * v_[i];
  return p;
}

double ExplicitSolver::total_mass() const
{
  double m = 0;
  for (std::size_t i = 0; i < mass_.size(); i += 2)
    m += mass_[i];
  return m;
}

std::size_t ExplicitSolver::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return bonds_.memory_bytes() + contact_.memory_bytes() + b(body_) + b(node_body_) + b(x_) +
         b(cells_) + b(section_) + b(u_) + b(v_) + b(a_) + b(f_) + b(mass_) + b(minv_) +
         b(load_prev_) + b(react_prev_) + b(slots_) + elements_.memory_bytes();
}

} // namespace fdem::solver
