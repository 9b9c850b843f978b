#pragma once
/// The yardstick of fdem-bench: a minimal central-difference loop over
/// linear elastic triangles, written by hand with flat arrays of its own.
/// It is not a copy of the library and not a variant of it to adopt: it is
/// the reference the library's step is measured against in the same run
/// (the issue quotes about 125 M element-updates/s for it on this machine).

#include "model/model.h"

#include <array>
#include <cstdint>
#include <vector>

namespace fdem::bench
{

/// Flat arrays of its own: connectivity, the six shape-function gradients
/// and the volume per element, one stiffness, u, v, 1/m and one force
/// buffer per thread.
struct MinimalLoop
{
  std::int32_t ne = 0;
  std::vector<std::int32_t> conn;        // 3 per element
  std::vector<double> geom;              // 7 per element: b0 b1 b2 c0 c1 c2 V
  std::array<double, 6> q{};             // Q11 Q12 Q16 Q22 Q26 Q66
  std::vector<double> u, v, minv;        // per dof; minv = 0 on fixed dofs
  std::vector<std::vector<double>> fbuf; // one force buffer per thread
  std::int32_t load_dof = 0;
  double load = 0, dt = 0;

  /// On the mesh, first section, constraints, first load and initial
  /// velocity of `m`; dt = 0.9 x the library's stable step of its triangles.
  MinimalLoop(const model::Model& m, int threads);
  /// Bytes of its arrays.
  std::size_t memory_bytes() const;
};

/// f += f_int(u) of the elements [e0, e1).
void minimal_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                    const double* __restrict geom, const std::array<double, 6>& qa,
                    const double* __restrict u, double* __restrict f);

/// One step of the minimal loop: each thread integrates a contiguous share
/// of the elements into its own force buffer, then the node update sums the
/// buffers (and zeroes them) - the simplest correct threaded loop.
void minimal_step(MinimalLoop& m, int threads);

} // namespace fdem::bench
