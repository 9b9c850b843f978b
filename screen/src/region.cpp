#include "region.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

namespace fdem::screen
{
namespace
{
struct Grid
{
  double h;
  std::unordered_map<std::int64_t, std::vector<std::int32_t>> bucket;
  static std::int64_t key(std::int64_t i, std::int64_t j) { return (i << 32) ^ (j & 0xffffffff); }
  std::int64_t cell(double v) const { return static_cast<std::int64_t>(std::floor(v / h)); }
  Grid(std::span<const Point2> pts, double spacing) : h(spacing)
  {
    for (std::size_t k = 0; k < pts.size(); ++k)
      bucket[key(cell(pts[k].x), cell(pts[k].y))].push_back(static_cast<std::int32_t>(k));
  }
  template <typename F> void near(const Point2& q, F&& f) const
  {
    const std::int64_t i = cell(q.x), j = cell(q.y);
    for (std::int64_t di = -1; di <= 1; ++di)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
        if (auto it = bucket.find(key(i + di, j + dj)); it != bucket.end())
          for (std::int32_t k : it->second)
            f(k);
  }
};
} // namespace

std::vector<char> within_reach(std::span<const Point2> cells, std::span<const Point2> seeds,
                               double reach)
{
  std::vector<char> in(cells.size(), 0);
  if (seeds.empty())
    return in;
  const double h = std::max(reach, 1e-9);
  const Grid g(seeds, h);
  const double r2 = reach * reach * (1 + 1e-12) + 1e-18;
  for (std::size_t i = 0; i < cells.size(); ++i)
    g.near(cells[i],
           [&](std::int32_t k)
           {
             const double dx = cells[i].x - seeds[static_cast<std::size_t>(k)].x;
             const double dy = cells[i].y - seeds[static_cast<std::size_t>(k)].y;
             if (dx * dx + dy * dy <= r2)
               in[i] = 1;
           });
  return in;
}

std::vector<Box> cluster_boxes(std::span<const Point2> pts, double link, double pad)
{
  const std::size_t n = pts.size();
  std::vector<std::int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t a)
  {
    while (parent[static_cast<std::size_t>(a)] != a)
    {
      parent[static_cast<std::size_t>(a)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
      a = parent[static_cast<std::size_t>(a)];
    }
    return a;
  };
  const Grid g(pts, std::max(link, 1e-9));
  const double l2 = link * link * (1 + 1e-12);
  for (std::size_t i = 0; i < n; ++i)
    g.near(pts[i],
           [&](std::int32_t k)
           {
             const double dx = pts[i].x - pts[static_cast<std::size_t>(k)].x;
             const double dy = pts[i].y - pts[static_cast<std::size_t>(k)].y;
             if (dx * dx + dy * dy <= l2)
             {
               const std::int32_t a = find(static_cast<std::int32_t>(i)), b = find(k);
               if (a != b)
                 parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
             }
           });
  std::unordered_map<std::int32_t, Box> boxes;
  for (std::size_t i = 0; i < n; ++i)
  {
    const std::int32_t r = find(static_cast<std::int32_t>(i));
    auto [it, fresh] = boxes.try_emplace(r, Box{pts[i].x, pts[i].y, pts[i].x, pts[i].y, 0});
    Box& b = it->second;
    b.x0 = std::min(b.x0, pts[i].x);
    b.y0 = std::min(b.y0, pts[i].y);
    b.x1 = std::max(b.x1, pts[i].x);
    b.y1 = std::max(b.y1, pts[i].y);
    ++b.cells;
  }
  std::vector<Box> out;
  for (auto& [r, b] : boxes)
    out.push_back({b.x0 - pad, b.y0 - pad, b.x1 + pad, b.y1 + pad, b.cells});
  std::sort(out.begin(), out.end(),
            [](const Box& a, const Box& b)
            {
              if (a.cells != b.cells)
                return a.cells > b.cells;
              if (a.x0 != b.x0)
                return a.x0 < b.x0;
              return a.y0 < b.y0;
            });
  return out;
}

} // namespace fdem::screen
