#include "contact/cohesive_law.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace fdem::contact
{

MixedModeOpenings mixed_mode_openings(const CohesiveLaw& law, double beta)
{
  const double K = law.penalty;
  const double d3 = law.normal_strength / K, ds = law.shear_strength / K;
  MixedModeOpenings m;
  if (beta >= 1e29) // pure shear
  {
    m.onset = ds;
    m.Gc = law.GIIc;
    m.final = 2 * m.Gc / (K * m.onset);
    return m;
  }
  const double b2 = beta * beta;
  m.onset = d3 * ds * std::sqrt((1 + b2) / (ds * ds + b2 * d3 * d3));
  if (law.mixed_mode == MixedMode::benzeggagh_kenane)
  {
    m.Gc = law.GIc + (law.GIIc - law.GIc) * std::pow(b2 / (1 + b2), law.eta);
    m.final = 2 * m.Gc / (K * m.onset);
  }
  else
  {
    // Linear power law: G_I / GIc + G_II / GIIc = 1 with G_I, G_II the
    // energies of the normal and shear components at failure.
    m.final = 2 * (1 + b2) / (K * m.onset) / (1 / law.GIc + b2 / law.GIIc);
    m.Gc = 0.5 * K * m.onset * m.final;
  }
  return m;
}

namespace
{
/// Energy dissipated per unit area by the bilinear law when the largest
/// opening reaches d (onset d0, final df, penalty K): work along the curve
/// minus the energy stored on the secant unloading branch.
double bilinear_dissipation(double K, double d0, double df, double d)
{
  if (d <= d0)
    return 0;
  if (d >= df)
    return 0.5 * K * d0 * df;
  const double t0 = K * d0;
  const double t = t0 * (df - d) / (df - d0);
  const double work = 0.5 * t0 * d0 + 0.5 * (t0 + t) * (d - d0);
  return work - 0.5 * t * d;
}
} // namespace

CohesiveResponse cohesive_update(const CohesiveLaw& law, CohesiveState& state, double dn, double dt)
{
  CohesiveResponse r;
  const double K = law.penalty;
  const double dn_open = std::max(dn, 0.0);
  const double dm = std::hypot(dn_open, dt);
  r.mixity = dn_open > 0 ? std::abs(dt) / dn_open : 1e30;
  // The onset opening of any mixity lies between N/K and T/K: while the
  // largest opening is below both, an undamaged bond only records it.
  const bool may_damage =
      state.damage > 0 ||
      std::max(state.max_opening, dm) > std::min(law.normal_strength, law.shear_strength) / K;
  if (!may_damage)
    state.max_opening = std::max(state.max_opening, dm);
  else if (state.damage < 1)
  {
    const auto m = mixed_mode_openings(law, r.mixity);
    const double d_prev = state.max_opening;
    state.max_opening = std::max(state.max_opening, dm);
    if (state.max_opening > m.onset)
    {
      const double dmax = state.max_opening;
      const double d =
          dmax >= m.final ? 1.0 : m.final * (dmax - m.onset) / (dmax * (m.final - m.onset));
      state.damage = std::max(state.damage, std::clamp(d, 0.0, 1.0));
      const double before = bilinear_dissipation(K, m.onset, m.final, d_prev);
      const double after = bilinear_dissipation(K, m.onset, m.final, state.max_opening);
      r.dissipated = std::max(0.0, after - before);
      // A failing bond has dissipated Gc in all.
      if (state.damage >= 1)
        r.dissipated = std::max(0.0, m.Gc - state.dissipated);
      state.dissipated += r.dissipated;
    }
  }
  const double k = K * (1 - state.damage);
  r.tn = dn > 0 ? k * dn : K * dn; // compression: undamaged penalty
  r.tt = k * dt;
  r.stored = 0.5 * k * (dn_open * dn_open + dt * dt) + (dn < 0 ? 0.5 * K * dn * dn : 0.0);
  r.initiated = state.damage > 0;
  r.failed = state.damage >= 1;
  return r;
}

std::string cohesive_law_problem(const CohesiveLaw& law)
{
  if (!(law.penalty > 0))
    return "the penalty must be positive";
  if (!(law.normal_strength > 0) || !(law.shear_strength > 0))
    return "the strengths must be positive";
  if (!(law.GIc > 0) || !(law.GIIc > 0))
    return "the fracture energies must be positive";
  if (!(law.eta > 0))
    return "the Benzeggagh-Kenane exponent must be positive";
  // The softening branch must exist in each mode: the final opening beyond
  // the onset, G_c > strength^2 / (2 K).
  auto snap_back = [&law](const char* G, const char* S, double Gc, double strength)
  {
    const double g0 = 0.5 * strength * strength / law.penalty;
    if (Gc > g0)
      return std::string();
    return fmt::format("{0} = {2:g} is below {1}^2 / (2 K) = {3:g}^2 / (2 * {4:g}) = {5:.6g}: the "
                       "penalty is too soft for the strength (snap-back); raise the penalty "
                       "above {1}^2 / (2 {0}) = {6:.6g} or {0} above {5:.6g}",
                       G, S, Gc, strength, law.penalty, g0, 0.5 * strength * strength / Gc);
  };
  if (auto why = snap_back("GIc", "N", law.GIc, law.normal_strength); !why.empty())
    return why;
  return snap_back("GIIc", "T", law.GIIc, law.shear_strength);
}

} // namespace fdem::contact
