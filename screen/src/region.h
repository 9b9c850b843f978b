#pragma once
/// Marking: which cells of a ply or interface are critical, the region
/// grown from them by the margin, and its geometric description (the
/// clusters' bounding boxes). Pure geometry on cell centroids: the same
/// answer on any partition of the mesh.

#include <array>
#include <span>
#include <vector>

namespace fdem::screen
{

struct Point2
{
  double x = 0, y = 0;
};

/// For every cell centroid c[i]: whether it lies within `reach` (in-plane
/// distance) of one of the seeds. Linear in the number of cells and seeds
/// (a bucket grid of the seeds with spacing max(reach, tiny)).
std::vector<char> within_reach(std::span<const Point2> cells, std::span<const Point2> seeds,
                               double reach);

/// An axis-aligned box [x0, x1] x [y0, y1] around a cluster of cells.
struct Box
{
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int cells = 0; ///< how many centroids it holds
};

/// Single-linkage clusters of the points (two points are linked when
/// their distance is at most `link`), each as the bounding box of its
/// points grown by `pad`; largest first, then by x0, y0.
std::vector<Box> cluster_boxes(std::span<const Point2> pts, double link, double pad);

} // namespace fdem::screen
