#pragma once
/// The cell of a 2D triangle mesh whose centroid is nearest a point (for
/// tests that pick an element by where it is).

#include <cmath>
#include <cstdint>
#include <vector>

namespace fdem::test
{

inline std::int32_t cell_at(const std::vector<double>& x, const std::vector<std::int32_t>& cells,
                            double px, double py)
{
  std::int32_t best = -1;
  double bd = 1e300;
  for (std::size_t c = 0; c < cells.size() / 3; ++c)
  {
    double gx = 0, gy = 0;
    for (int k = 0; k < 3; ++k)
      gx += x[2 * cells[3 * c + k]] / 3, gy += x[2 * cells[3 * c + k] + 1] / 3;
    const double d = std::hypot(gx - px, gy - py);
    if (d < bd)
      bd = d, best = static_cast<std::int32_t>(c);
  }
  return best;
}

} // namespace fdem::test
