// The ENF specimen of test_delamination.cpp with one parameter changed:
// the study behind the explanation of the ENF peak in docs/verification.md
// ("Delamination specimens against beam theory"). Not a test: it prints one
// row per run,
//
//   delamination_study --layers 6 --penalty 1e6
//
// the peak and the initial stiffness against simple and corrected beam
// theory (crack length a + 0.42 chi h), the kinetic energy against the
// external work at the peak, the fracture energy per unit of new crack area
// while the crack runs against GIIc, the largest energy error and the run
// time. --csv FILE writes the curve (write_curve, corrected theory).
#include "delamination_support.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

using namespace fdem::verification;

int main(int argc, char** argv)
{
  CLI::App app{"ENF specimen of the delamination verification with one parameter changed"};
  EnfSpec s;
  s.damping = 2000;
  double window = 0.05;
  std::string csv;
  app.add_option("--layers", s.layers, "cells through each arm");
  app.add_option("--penalty", s.penalty, "interface K, N/mm^3");
  app.add_option("--shear-strength", s.shear_strength, "interface T, MPa");
  app.add_option("--contact-penalty", s.contact_penalty, "crack-face contact penalty, N/mm^3");
  app.add_option("--friction", s.friction, "crack-face Coulomb coefficient");
  app.add_option("--rate", s.deflection_rate, "load-point velocity, mm/s");
  app.add_option("--ramp", s.ramp, "ramp to the velocity, s");
  app.add_option("--damping", s.damping, "mass damping alpha, 1/s");
  app.add_option("--window", window, "half window of the load filter, mm");
  app.add_option("--csv", csv, "write the curve to this file");
  CLI11_PARSE(app, argc, argv);

  const EnfTheory simple(s), corrected(s, true);
  const auto start = std::chrono::steady_clock::now();
  const Curve c = run_enf(s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!csv.empty())
    write_curve(
        csv, c, [&](double d) { return simple.load(d); },
        [&](double d) { return corrected.load(d); });

  const auto sm = c.smoothed(window);
  const auto ipk =
      static_cast<std::size_t>(std::max_element(sm.load.begin(), sm.load.end()) - sm.load.begin());
  const double dc = simple.compliance(s.crack) * simple.critical_load();
  const double k = c.stiffness(0.2 * dc, 0.8 * dc);
  // Fracture energy per new crack area from a0 + 2 mm to 0.9 L.
  std::size_t i1 = 0, i2 = 0;
  for (std::size_t i = 0; i < c.crack.size(); ++i)
  {
    if (c.crack[i] < s.crack + 2)
      i1 = i;
    if (c.crack[i] < 0.9 * s.half_span)
      i2 = i;
  }
  const double G = (c.fracture[i2] - c.fracture[i1]) / (s.width * (c.crack[i2] - c.crack[i1]));

  std::printf("layers %d K %.3g T %.4g contact %.3g mu %.3g rate %.4g ramp %.3g alpha %.4g "
              "window %.3g\n",
              s.layers, s.penalty, s.shear_strength, s.contact_penalty, s.friction,
              s.deflection_rate, s.ramp, s.damping, window);
  std::printf("  cells %d steps %ld time %.0f s\n", c.cells, c.steps, seconds);
  std::printf("  theory: P_c %.2f N (simple), %.2f N (corrected, a + %.4f mm)\n",
              simple.critical_load(), corrected.critical_load(), corrected.da);
  std::printf("  stiffness / simple %.4f  / corrected %.4f\n", k * simple.compliance(s.crack),
              k * corrected.compliance(s.crack));
  std::printf("  peak %.2f N (filtered) at %.4f mm: / simple %.4f  / corrected %.4f  raw / "
              "corrected %.4f\n",
              sm.load[ipk], c.delta[ipk], sm.load[ipk] / simple.critical_load(),
              sm.load[ipk] / corrected.critical_load(), c.peak_load() / corrected.critical_load());
  std::printf("  at the peak: crack %.3f mm, kinetic / work %.2e\n", c.crack[ipk],
              c.kinetic[ipk] / c.work[ipk]);
  std::printf("  G / GIIc %.4f (crack %.2f -> %.2f mm)\n", G / simple.GIIc, c.crack[i1],
              c.crack[i2]);
  std::printf("  energy error: largest %.2e (t = %.4g s), last %.2e; abrupt release %.2e N mm\n",
              c.max_energy_error, c.max_energy_error_time, c.energy_error, c.abrupt_release);
  return 0;
}
