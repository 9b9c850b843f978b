#include "element/failure_band.h"

#include "core/error.h"
#include "material/hoffman.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fdem::element
{

void check_failure_model(const Section& sec, const std::string& source)
{
  if (const auto why = material::hoffman_problem(sec.failure.strengths); !why.empty())
    throw InputError(fmt::format("{}: part '{}': {}", source, sec.name, why));
}

void ply_direction(const SectionFailure& f, double& c, double& s)
{
  const double a = f.angle_deg * std::numbers::pi / 180;
  c = std::cos(a), s = std::sin(a);
}

void band_widths(const SectionFailure& f, std::span<const double> x, int dim,
                 std::span<const std::int32_t> nodes, double fallback, double lc[2])
{
  lc[0] = lc[1] = fallback;
  if (!f.projected_band)
    return;
  // The element's extent along the crack normal of each mode: the fibre
  // direction for fibre failure, across it for matrix cracks.
  double c = 1, s = 0;
  ply_direction(f, c, s);
  const double nf[2] = {c, s}, nm[2] = {-s, c};
  for (int k = 0; k < 2; ++k)
  {
    const double* n = k == 0 ? nf : nm;
    double lo = 1e300, hi = -1e300;
    for (const std::int32_t v : nodes)
    {
      const auto i = static_cast<std::size_t>(dim) * static_cast<std::size_t>(v);
      const double p = x[i] * n[0] + x[i + 1] * n[1];
      lo = std::min(lo, p), hi = std::max(hi, p);
    }
    lc[k] = hi - lo;
  }
}

void check_band(const Section& sec, std::int32_t e, const double lc[2], std::span<const double> x,
                int dim, std::span<const std::int32_t> nodes, const std::string& source,
                const char* fallback_name)
{
  const auto& f = sec.failure;
  material::ElasticMaterial m;
  m.E1 = f.E1, m.E2 = f.E2, m.G12 = f.G12;
  const auto st = material::complete_strengths(f.strengths);
  for (const auto mode : {material::FailureMode::fibre, material::FailureMode::matrix})
  {
    const bool fibre = mode == material::FailureMode::fibre;
    const double Gf = fibre ? f.Gf_fibre : f.Gf_matrix;
    const double lmax = material::max_band_width(m, st, mode, Gf);
    const double l = lc[fibre ? 0 : 1];
    if (l < lmax)
      continue;
    double centre[3] = {0, 0, 0};
    for (const std::int32_t v : nodes)
      for (int d = 0; d < dim; ++d)
        centre[d] += x[static_cast<std::size_t>(dim) * static_cast<std::size_t>(v) + d];
    std::string where;
    for (int d = 0; d < dim; ++d)
      where +=
          fmt::format("{}{:.6g}", d ? ", " : "", centre[d] / static_cast<double>(nodes.size()));
    throw InputError(fmt::format(
        "{}: part '{}': element {} (centroid ({})) has the band width {} = {:.4g} mm, above the "
        "largest {:.4g} mm for which the {} softening (fracture energy {:g} N/mm) does not snap "
        "back; refine the mesh there or raise the fracture energy",
        source, sec.name, e, where, f.projected_band ? "(width across the crack)" : fallback_name,
        l, lmax, fibre ? "fibre" : "matrix", Gf));
  }
}

} // namespace fdem::element
