#pragma once
/// What a screening run found (analysis.h fills it, output.h writes it).

#include "region.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fdem::screen
{

struct StepRecord
{
  double factor = 0; ///< static: the load factor (1: the envelope); newmark: the largest |history
                     ///< factor| at `time`
  double time = 0;   ///< newmark: the time, s (static: 0)
  double kinetic_energy = 0; ///< newmark: 1/2 v.M.v (N mm)
  int iterations = 0;
  double residual = 0; ///< final |R| / |F_ext|
  std::vector<std::array<double, 3>> probe_u;
  double peak_ply_index = 0;    ///< largest Hoffman (or von Mises) index
  double peak_interlaminar = 0; ///< largest Chang-Springer index
  double plastic_volume = 0;    ///< volume of the cells with plastic strain
  double external_work = 0;     ///< work of the loads on u (N mm)
};

/// What one ply or interface contributes to the region.
struct RegionPart
{
  int index = 0;                 ///< ply or interface number (from the bottom, 0-based)
  double peak = 0;               ///< its largest index
  std::array<double, 3> where{}; ///< centroid of the cell holding it
  std::int64_t seeds = 0;        ///< cells at or above the threshold
  std::int64_t marked = 0;       ///< cells in the grown region
  double marked_volume = 0;
  std::vector<Point2> cells; ///< in-plane centroids of the marked cells (sorted)
  std::vector<Box> boxes;    ///< clusters of them
};

struct ScreenResult
{
  std::vector<StepRecord> steps;
  std::vector<RegionPart> plies, interfaces;
  std::int64_t cells = 0, cells_marked = 0, dofs = 0;
  double volume = 0, marked_volume = 0;
  double peak_hoffman = 0, peak_von_mises = 0, peak_chang_springer = 0;
  std::array<double, 3> applied_force{}; ///< the loads' resultant at the envelope, as meshed (N)
  double wall_time = 0;
  int ranks = 1;
  std::string summary; ///< the one-paragraph text summary
};

} // namespace fdem::screen
