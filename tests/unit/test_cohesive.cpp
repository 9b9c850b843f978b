// The mixed-mode bilinear cohesive law against its closed forms
// (shared/reference/verification.md, "Cohesive interface law").
#include "contact/cohesive_law.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

using namespace fdem::contact;

namespace
{
/// AS4/PEEK interface (verification.md): K = 1e5 N/mm^3, N = 80, S = 100 MPa,
/// GIc = 0.969, GIIc = 1.719 N/mm, eta = 2.284.
CohesiveLaw as4_peek(MixedMode mm = MixedMode::benzeggagh_kenane)
{
  return {1e5, 80.0, 100.0, 0.969, 1.719, 2.284, mm};
}

struct PathResult
{
  double work = 0, dissipated = 0, peak_tn = 0, peak_tt = 0, peak_index = 0;
  double worst_balance = 0; ///< largest |work - stored - dissipated| along the path
  bool failed = false;
};

/// Open one bond along a straight path (cos a, sin a) to `to` in n steps;
/// integrate the work by the trapezoidal rule.
PathResult open_bond(const CohesiveLaw& law, double angle, double to, int n)
{
  CohesiveState st;
  PathResult r;
  double tn_prev = 0, tt_prev = 0, dn_prev = 0, dt_prev = 0, peak = 0;
  for (int i = 1; i <= n; ++i)
  {
    const double d = to * i / n;
    const double dn = d * std::cos(angle), dt = d * std::sin(angle);
    const auto c = cohesive_update(law, st, dn, dt);
    r.work += 0.5 * (tn_prev + c.tn) * (dn - dn_prev) + 0.5 * (tt_prev + c.tt) * (dt - dt_prev);
    r.dissipated += c.dissipated;
    const double t = std::hypot(c.tn, c.tt);
    if (t > peak)
    {
      peak = t;
      r.peak_tn = c.tn;
      r.peak_tt = c.tt;
    }
    // Energy balance along the path: work = stored + dissipated, to the
    // trapezoidal rule's error at the kink (measured 6.5e-10 GIIc on the
    // mixed path to failure; the limit covers every path of these tests).
    r.worst_balance = std::max(r.worst_balance, std::abs(r.work - c.stored - r.dissipated));
    EXPECT_NEAR(r.work, c.stored + r.dissipated, 3e-9 * law.GIIc) << "step " << i;
    tn_prev = c.tn, tt_prev = c.tt, dn_prev = dn, dt_prev = dt;
    r.failed = c.failed;
  }
  return r;
}
} // namespace

// One bond opened to failure dissipates G_Ic (mode I), G_IIc (mode II) and
// the Benzeggagh-Kenane value (mixed, beta = 1) to round-off (measured 0,
// limit 1e-12): the law integrates its bilinear curve in closed form; the
// trapezoidal work of 2e5 increments agrees to 3e-9 (measured 8e-15 and
// 2e-14 in modes I and II, 9.3e-10 for the mixed path: the only error is
// at the kink).
TEST(CohesiveLaw, DissipatesTheFractureEnergyOfEachMode)
{
  const auto law = as4_peek();
  const double b2 = 1.0; // beta = 1
  const double gc_bk = law.GIc + (law.GIIc - law.GIc) * std::pow(b2 / (1 + b2), law.eta);
  struct Case
  {
    const char* name;
    double angle, gc;
  } cases[] = {{"mode I", 0.0, law.GIc},
               {"mode II", 0.5 * 3.14159265358979323846, law.GIIc},
               {"mixed, beta = 1", 0.25 * 3.14159265358979323846, gc_bk}};
  for (const auto& c : cases)
  {
    const auto r = open_bond(law, c.angle, 0.1, 200000);
    std::printf("%s: dissipated %.3e, work %.3e relative to Gc; work - stored - dissipated %.3e "
                "GIIc at worst along the path\n",
                c.name, r.dissipated / c.gc - 1, r.work / c.gc - 1, r.worst_balance / law.GIIc);
    EXPECT_TRUE(r.failed) << c.name;
    EXPECT_NEAR(r.dissipated, c.gc, 1e-12 * c.gc) << c.name;
    EXPECT_NEAR(r.work, c.gc, 3e-9 * c.gc) << c.name;
  }
}

// Initiation follows the quadratic (Chang-Springer) criterion of eq (17):
// peak normal traction N in mode I, peak shear T in mode II, and
// (tn/N)^2 + (tt/T)^2 = 1 at the peak of a mixed path. The peaks of the
// pure modes are within one increment of the path, 1e-3 (measured 0: the
// onset lies on the path's grid); the criterion at the mixed peaks within
// 6e-5 (measured -2.0e-5 at worst).
TEST(CohesiveLaw, InitiationFollowsTheQuadraticCriterion)
{
  const auto law = as4_peek();
  const auto m1 = open_bond(law, 0.0, 0.05, 100000);
  std::printf("mode I peak %.3e, ", m1.peak_tn / law.normal_strength - 1);
  EXPECT_NEAR(m1.peak_tn, law.normal_strength, 1e-3 * law.normal_strength);
  const auto m2 = open_bond(law, 0.5 * 3.14159265358979323846, 0.05, 100000);
  std::printf("mode II peak %.3e relative to the strength\n", m2.peak_tt / law.shear_strength - 1);
  EXPECT_NEAR(m2.peak_tt, law.shear_strength, 1e-3 * law.shear_strength);
  for (double a : {0.3, 0.7, 1.1})
  {
    const auto m = open_bond(law, a, 0.05, 100000);
    const double f =
        std::pow(m.peak_tn / law.normal_strength, 2) + std::pow(m.peak_tt / law.shear_strength, 2);
    std::printf("angle %.1f: criterion at the peak 1 %+.3e\n", a, f - 1);
    EXPECT_NEAR(f, 1.0, 6e-5) << "angle " << a;
  }
}

// Damage is irreversible: unloading goes back along the secant, reloading
// follows it up to the previous largest opening; compression is not damaged.
TEST(CohesiveLaw, DamageIsIrreversibleAndCompressionIsPenalty)
{
  const auto law = as4_peek();
  CohesiveState st;
  const auto mo = mixed_mode_openings(law, 0.0);
  const double d_mid = 0.5 * (mo.onset + mo.final);
  cohesive_update(law, st, d_mid, 0.0);
  const double dmg = st.damage;
  EXPECT_GT(dmg, 0.0);
  const auto unl = cohesive_update(law, st, 0.5 * d_mid, 0.0);
  EXPECT_DOUBLE_EQ(st.damage, dmg);
  EXPECT_NEAR(unl.tn, law.penalty * (1 - dmg) * 0.5 * d_mid, 1e-9 * law.normal_strength);
  EXPECT_EQ(unl.dissipated, 0.0);
  const auto comp = cohesive_update(law, st, -1e-4, 0.0);
  EXPECT_DOUBLE_EQ(comp.tn, -law.penalty * 1e-4);
  EXPECT_DOUBLE_EQ(st.damage, dmg);
}

// The power-law variant at beta = 1: G_I / GIc + G_II / GIIc = 1 with
// G_I = G_II = Gc / 2 at beta = 1.
TEST(CohesiveLaw, PowerLawMixedMode)
{
  const auto law = as4_peek(MixedMode::power_law);
  const auto m = mixed_mode_openings(law, 1.0);
  EXPECT_NEAR(0.5 * m.Gc / law.GIc + 0.5 * m.Gc / law.GIIc, 1.0, 1e-12);
  const auto r = open_bond(law, 0.25 * 3.14159265358979323846, 0.1, 200000);
  std::printf("power law: dissipated %.3e relative to Gc\n", r.dissipated / m.Gc - 1);
  EXPECT_NEAR(r.dissipated, m.Gc, 1e-12 * m.Gc); // round-off: the closed form (measured 0)
}

TEST(CohesiveLaw, RefusesBadParameters)
{
  auto law = as4_peek();
  EXPECT_EQ(cohesive_law_problem(law), "");
  law.penalty = 10; // N^2 / (2 K) = 320 > GIc
  const std::string why = cohesive_law_problem(law);
  EXPECT_NE(why.find("snap-back"), std::string::npos) << why;
  // The message prints the threshold N^2 / (2 K) = 80^2 / 20 = 320.
  EXPECT_NE(why.find("= 320:"), std::string::npos) << why;
  law = as4_peek();
  law.normal_strength = 0;
  EXPECT_NE(cohesive_law_problem(law), "");
}
