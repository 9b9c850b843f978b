#pragma once
/// The Hoffman law of paper section 6 as a material law of the element
/// sets (material/law.h): the criterion and return mapping of
/// material/hoffman.h with fracture-energy softening. Per point: the
/// plastic strain (MaterialState::strain) and the history [kappa,
/// kappa_u], kappa_u 0 until the point first yields; the mode chosen at
/// first yield (fibre when the fibre terms make at least half of the
/// criterion) sets f_t (Xt or Yt) and G_f, so kappa_u = 2 G_f / (f_t l_c).

#include "element/section.h"
#include "io/toml_reader.h"
#include "material/hoffman.h"
#include "material/law.h"

#include <algorithm>
#include <cstdint>
#include <string>

namespace fdem::material
{

struct HoffmanLaw
{
  static constexpr const char* name = "hoffman";
  /// History slots.
  static constexpr int kappa = 0, kappa_u = 1;

  /// The fracture energies fracture_energy_fibre, fracture_energy_matrix.
  static void read(const io::TableReader& f, element::SectionFailure& sf);
  /// hoffman_problem of the strengths: positive, convex and closed.
  static std::string problem(const element::SectionFailure& sf);

  /// The softening of a point: f_t and G_f of its mode.
  struct Modes
  {
    double ft_fibre = 0, ft_matrix = 0, Gf_fibre = 0, Gf_matrix = 0;
    Softening softening(std::uint8_t mode, const double lc[2]) const
    {
      const bool fibre = mode == static_cast<std::uint8_t>(FailureMode::fibre);
      return softening_for(fibre ? ft_fibre : ft_matrix, fibre ? Gf_fibre : Gf_matrix,
                           lc[fibre ? 0 : 1]);
    }
    double ft(std::uint8_t mode) const
    {
      return mode == static_cast<std::uint8_t>(FailureMode::fibre) ? ft_fibre : ft_matrix;
    }
  };
  static Modes modes(const element::SectionFailure& sf);

  static double softening(const double* h) { return h[kappa_u] > 0 ? h[kappa] / h[kappa_u] : 0.0; }

  struct PlaneStress
  {
    struct Data
    {
      HoffmanPlaneStress h;
      Modes m;
      /// The criterion at sbar = 1 in global axes (T^T P T, T^T p; T the
      /// stress rotation to the ply axes): the check of points that never
      /// yielded, without rotating their stress.
      double Pg[6] = {0, 0, 0, 0, 0, 0}; ///< 11 12 16 22 26 66
      double pg[3] = {0, 0, 0};
    };
    static constexpr int history = 2;
    static Data make(const element::SectionFailure& sf, const PlyAxes2D& ax);

    static bool may_onset(const Data& d, const double s[3])
    {
      const double sxx = s[0], syy = s[1], sxy = s[2];
      return 0.5 * (d.Pg[0] * sxx * sxx + 2 * d.Pg[1] * sxx * syy + 2 * d.Pg[2] * sxx * sxy +
                    d.Pg[3] * syy * syy + 2 * d.Pg[4] * syy * sxy + d.Pg[5] * sxy * sxy) +
                 d.pg[0] * sxx + d.pg[1] * syy + d.pg[2] * sxy >
             1;
    }

    /// First yield picks the mode and its softening; then the return.
    static PointUpdate update(const Data& d, const PlyAxes2D& ax, const double lc[2],
                              const double eps[3], PointState p, double sm[3])
    {
      PointUpdate u;
      double* ep = p.strain;
      double* h = p.history;
      const auto& Q = ax.Qm;
      const double ee[3] = {eps[0] - ep[0], eps[1] - ep[1], eps[2] - ep[2]};
      for (int i = 0; i < 3; ++i)
        sm[i] = Q[3 * i] * ee[0] + Q[3 * i + 1] * ee[1] + Q[3 * i + 2] * ee[2];
      if (h[kappa_u] == 0 && hoffman_phi(d.h, sm, 1.0) > 0)
      {
        // First yield: the mode of this stress sets the softening law.
        p.mode = static_cast<std::uint8_t>(failure_mode(d.h, sm));
        h[kappa_u] = d.m.softening(p.mode, lc).kappa_u;
      }
      if (h[kappa_u] > 0)
      {
        const Softening soft{d.m.ft(p.mode), h[kappa_u]};
        PlasticState ps;
        ps.eps_p[0] = ep[0], ps.eps_p[1] = ep[1], ps.eps_p[2] = ep[2];
        ps.kappa = h[kappa];
        double sr[3];
        const auto r = hoffman_return(d.h, ax.Qm, soft, eps, ps, sr);
        if (!r.converged)
          u.converged = false;
        else if (r.plastic)
        {
          u.inelastic = true;
          u.failed = r.failed;
          u.dissipation = r.dissipation;
          if (r.failed)
            u.trial_energy = 0.5 * (sm[0] * (eps[0] - ep[0]) + sm[1] * (eps[1] - ep[1]) +
                                    sm[2] * (eps[2] - ep[2]));
          ep[0] = ps.eps_p[0], ep[1] = ps.eps_p[1], ep[2] = ps.eps_p[2];
          h[kappa] = ps.kappa;
          std::copy(sr, sr + 3, sm);
        }
      }
      u.energy =
          0.5 * (sm[0] * (eps[0] - ep[0]) + sm[1] * (eps[1] - ep[1]) + sm[2] * (eps[2] - ep[2]));
      return u;
    }

    static double softening(const Data&, const double* h) { return HoffmanLaw::softening(h); }
    /// kappa_u for the child's band width; kappa kept.
    static void rebanded(const Data& d, const double lc[2], std::uint8_t mode, double* h)
    {
      h[kappa_u] = d.m.softening(mode, lc).kappa_u;
    }
  };

  struct Solid
  {
    struct Data
    {
      Hoffman3D h;
      Modes m;
      double Pg[36] = {}, pg[6] = {}; ///< the criterion at sbar = 1 in global axes
    };
    static constexpr int history = 2;
    static Data make(const element::SectionFailure& sf, const PlyAxes3D& ax);

    static bool may_onset(const Data& d, const double S[6])
    {
      double ps[6];
      for (int i = 0; i < 6; ++i)
      {
        double t = 0;
        for (int j = 0; j < 6; ++j)
          t += d.Pg[6 * i + j] * S[j];
        ps[i] = t;
      }
      double phi = 0;
      for (int i = 0; i < 6; ++i)
        phi += 0.5 * S[i] * ps[i] + d.pg[i] * S[i];
      return phi > 1;
    }

    static void mul6(const double* M, const double* v, double* out)
    {
      for (int i = 0; i < 6; ++i)
      {
        double t = 0;
        for (int j = 0; j < 6; ++j)
          t += M[6 * i + j] * v[j];
        out[i] = t;
      }
    }

    /// First yield picks the mode and its softening; then the 3D return.
    static PointUpdate update(const Data& d, const PlyAxes3D& ax, const double lc[2],
                              const double em[6], PointState p, double sm[6])
    {
      PointUpdate u;
      double* ep = p.strain;
      double* h = p.history;
      if (h[kappa_u] == 0)
      {
        // First yield: the mode and the softening of this point.
        mul6(ax.Cm.data(), em, sm);
        p.mode = static_cast<std::uint8_t>(failure_mode_3d(d.h, sm));
        h[kappa_u] = d.m.softening(p.mode, lc).kappa_u;
      }
      const Softening soft{d.m.ft(p.mode), h[kappa_u]};
      PlasticState3D ps;
      std::copy_n(ep, 6, ps.eps_p);
      ps.kappa = h[kappa];
      const auto r = hoffman_return_3d(d.h, ax.Cm, soft, em, ps, sm);
      if (!r.converged)
      {
        // The trial stress, for the message.
        double et[6];
        for (int i = 0; i < 6; ++i)
          et[i] = em[i] - ep[i];
        mul6(ax.Cm.data(), et, sm);
        u.converged = false;
        return u;
      }
      u.inelastic = r.plastic;
      u.failed = r.failed;
      u.dissipation = r.dissipation;
      if (r.failed)
      {
        // The elastic energy at the trial state (the strain about the old
        // plastic strain).
        double et[6], st6[6], psi = 0;
        for (int i = 0; i < 6; ++i)
          et[i] = em[i] - ep[i];
        mul6(ax.Cm.data(), et, st6);
        for (int i = 0; i < 6; ++i)
          psi += 0.5 * st6[i] * et[i];
        u.trial_energy = psi;
      }
      std::copy_n(ps.eps_p, 6, ep);
      h[kappa] = ps.kappa;
      double ee = 0;
      for (int i = 0; i < 6; ++i)
        ee += sm[i] * (em[i] - ep[i]);
      u.energy = 0.5 * ee;
      return u;
    }

    static double softening(const Data&, const double* h) { return HoffmanLaw::softening(h); }
    /// kappa_u for the child's band width, kappa scaled so that sbar = 1 -
    /// kappa / kappa_u is kept (a failed point stays exhausted).
    static void rebanded(const Data& d, const double lc[2], std::uint8_t mode, double* h)
    {
      const double ku = d.m.softening(mode, lc).kappa_u;
      h[kappa] = h[kappa] * (ku / h[kappa_u]);
      h[kappa_u] = ku;
    }
  };
};

} // namespace fdem::material
