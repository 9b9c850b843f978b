#include "analysis.h"
#include "screen_problem.h"

#include "core/error.h"
#include "material_point.h"
#include "mesh_builder.h"
#include "output.h"

#include "screen_hexahedron.h"
#include "screen_quadrilateral.h"
#include "screen_tetrahedron.h"
#include "screen_triangle.h"

#include <dolfinx/fem/Constant.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Expression.h>
#include <dolfinx/fem/Form.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/assembler.h>
#include <dolfinx/fem/petsc.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/la/petsc.h>
#include <dolfinx/mesh/MeshTags.h>
#include <dolfinx/mesh/utils.h>

#include <basix/finite-element.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

namespace fdem::screen
{
namespace
{
namespace fem = dolfinx::fem;
namespace dm = dolfinx::mesh;
using Function = fem::Function<double>;
using FunctionSpace = fem::FunctionSpace;

/// The compiled forms of one cell type (screen/forms/solid.py.in).
struct FormSet
{
  ufcx_form* residual;
  ufcx_form* jacobian;
  ufcx_form* work;
  ufcx_function_space* (*residual_space)(const char*);
  ufcx_function_space* (*jacobian_space)(const char*);
  ufcx_expression* strain;
  ufcx_form* mass;
  ufcx_function_space* (*mass_space)(const char*);
};

FormSet forms_for(const std::string& cell)
{
  if (cell == "hex")
    return {form_screen_hexahedron_residual,
            form_screen_hexahedron_jacobian,
            form_screen_hexahedron_external_work,
            functionspace_form_screen_hexahedron_residual,
            functionspace_form_screen_hexahedron_jacobian,
            expression_screen_hexahedron_strain,
            form_screen_hexahedron_mass,
            functionspace_form_screen_hexahedron_mass};
  if (cell == "tet")
    return {form_screen_tetrahedron_residual,
            form_screen_tetrahedron_jacobian,
            form_screen_tetrahedron_external_work,
            functionspace_form_screen_tetrahedron_residual,
            functionspace_form_screen_tetrahedron_jacobian,
            expression_screen_tetrahedron_strain,
            form_screen_tetrahedron_mass,
            functionspace_form_screen_tetrahedron_mass};
  if (cell == "quad")
    return {form_screen_quadrilateral_residual,
            form_screen_quadrilateral_jacobian,
            form_screen_quadrilateral_external_work,
            functionspace_form_screen_quadrilateral_residual,
            functionspace_form_screen_quadrilateral_jacobian,
            expression_screen_quadrilateral_strain,
            form_screen_quadrilateral_mass,
            functionspace_form_screen_quadrilateral_mass};
  return {form_screen_triangle_residual,
          form_screen_triangle_jacobian,
          form_screen_triangle_external_work,
          functionspace_form_screen_triangle_residual,
          functionspace_form_screen_triangle_jacobian,
          expression_screen_triangle_strain,
          form_screen_triangle_mass,
          functionspace_form_screen_triangle_mass};
}

double allreduce_sum(MPI_Comm comm, double v)
{
  double r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_SUM, comm);
  return r;
}
double allreduce_max(MPI_Comm comm, double v)
{
  double r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, comm);
  return r;
}
std::int64_t allreduce_sum(MPI_Comm comm, std::int64_t v)
{
  std::int64_t r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_SUM, comm);
  return r;
}

/// Every rank's doubles, concatenated in rank order, on every rank.
std::vector<double> allgather(MPI_Comm comm, const std::vector<double>& mine)
{
  int size = 1;
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  int total = 0;
  for (int r = 0; r < size; ++r)
  {
    displs[static_cast<std::size_t>(r)] = total;
    total += counts[static_cast<std::size_t>(r)];
  }
  std::vector<double> all(static_cast<std::size_t>(total));
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                 comm);
  return all;
}

std::vector<Point2> to_points(const std::vector<double>& xy)
{
  std::vector<Point2> p(xy.size() / 2);
  for (std::size_t i = 0; i < p.size(); ++i)
    p[i] = {xy[2 * i], xy[2 * i + 1]};
  return p;
}

/// Facets of the box face "x0" ... "z1" (all their vertices on it).
std::vector<std::int32_t>
face_facets(const dm::Mesh& mesh, int axis, double value, double tol,
            const std::function<bool(double, double, double)>& extra = nullptr)
{
  const int fdim = mesh.topology().dim() - 1;
  return dm::locate_entities_boundary(
      mesh, fdim,
      [&](const xt::xtensor<double, 2>& x)
      {
        xt::xtensor<bool, 1> m = xt::zeros<bool>({x.shape(1)});
        for (std::size_t i = 0; i < x.shape(1); ++i)
        {
          const bool on = std::abs(x(static_cast<std::size_t>(axis), i) - value) < tol;
          m(i) = on && (!extra || extra(x(0, i), x(1, i), x(2, i)));
        }
        return m;
      });
}

/// Axis and coordinate of a face name in the mesh's coordinates.
std::pair<int, double> face_plane(const Case& c, const std::string& face)
{
  const bool beam = c.structure == Structure::beam;
  const int a = face[0] - 'x';
  const int axis = beam && a == 2 ? 1 : a;
  const double ext[3] = {c.length, beam ? c.thickness : c.width, c.thickness};
  return {axis, face[1] == '0' ? 0.0 : ext[axis]};
}

/// Area (3D) or length (2D) of a boundary facet from its geometry nodes.
double facet_measure(std::span<const double> x, std::span<const std::int32_t> nodes,
                     dm::CellType cell)
{
  auto X = [&](std::size_t k, int d)
  { return x[3 * static_cast<std::size_t>(nodes[k]) + static_cast<std::size_t>(d)]; };
  auto cross_norm = [&](double a0, double a1, double a2, double b0, double b1, double b2)
  {
    return std::sqrt(std::pow(a1 * b2 - a2 * b1, 2) + std::pow(a2 * b0 - a0 * b2, 2) +
                     std::pow(a0 * b1 - a1 * b0, 2));
  };
  if (cell == dm::CellType::hexahedron) // quadrilateral facet, tensor-product order 0 1 / 2 3
    return 0.5 * cross_norm(X(3, 0) - X(0, 0), X(3, 1) - X(0, 1), X(3, 2) - X(0, 2),
                            X(2, 0) - X(1, 0), X(2, 1) - X(1, 1), X(2, 2) - X(1, 2));
  if (cell == dm::CellType::tetrahedron)
    return 0.5 * cross_norm(X(1, 0) - X(0, 0), X(1, 1) - X(0, 1), X(1, 2) - X(0, 2),
                            X(2, 0) - X(0, 0), X(2, 1) - X(0, 1), X(2, 2) - X(0, 2));
  return std::hypot(X(1, 0) - X(0, 0), X(1, 1) - X(0, 1));
}

/// Volume (area in 2D) of a cell of the generated meshes: axis-aligned
/// boxes and rectangles, or simplices.
double cell_measure(std::span<const double> x, std::span<const std::int32_t> nodes,
                    dm::CellType cell)
{
  auto X = [&](std::size_t k, int d)
  { return x[3 * static_cast<std::size_t>(nodes[k]) + static_cast<std::size_t>(d)]; };
  if (cell == dm::CellType::hexahedron || cell == dm::CellType::quadrilateral)
  {
    const int gd = cell == dm::CellType::hexahedron ? 3 : 2;
    double v = 1;
    for (int d = 0; d < gd; ++d)
    {
      double lo = X(0, d), hi = X(0, d);
      for (std::size_t k = 1; k < nodes.size(); ++k)
      {
        lo = std::min(lo, X(k, d));
        hi = std::max(hi, X(k, d));
      }
      v *= hi - lo;
    }
    return v;
  }
  if (cell == dm::CellType::tetrahedron)
  {
    double a[3], b[3], cc[3];
    for (int d = 0; d < 3; ++d)
    {
      a[d] = X(1, d) - X(0, d);
      b[d] = X(2, d) - X(0, d);
      cc[d] = X(3, d) - X(0, d);
    }
    return std::abs(a[0] * (b[1] * cc[2] - b[2] * cc[1]) - a[1] * (b[0] * cc[2] - b[2] * cc[0]) +
                    a[2] * (b[0] * cc[1] - b[1] * cc[0])) /
           6.0;
  }
  return 0.5 * std::abs((X(1, 0) - X(0, 0)) * (X(2, 1) - X(0, 1)) -
                        (X(2, 0) - X(0, 0)) * (X(1, 1) - X(0, 1)));
}

/// Modified Gram-Schmidt on PETSc vectors (MatNullSpaceCreate wants an
/// orthonormal set).
void VecOrthonormalize_modes(std::vector<Vec>& v)
{
  for (std::size_t i = 0; i < v.size(); ++i)
  {
    for (std::size_t j = 0; j < i; ++j)
    {
      PetscScalar d = 0;
      VecDot(v[i], v[j], &d);
      VecAXPY(v[i], -d, v[j]);
    }
    VecNormalize(v[i], nullptr);
  }
}

std::shared_ptr<FunctionSpace> dg_space(const std::shared_ptr<dm::Mesh>& mesh, int bs)
{
  const auto ct = dm::cell_type_to_basix_type(mesh->topology().cell_type());
  const basix::FiniteElement e = basix::create_element(
      basix::element::family::P, ct, 0, basix::element::lagrange_variant::equispaced, true);
  return std::make_shared<FunctionSpace>(fem::create_functionspace(mesh, e, bs));
}

std::shared_ptr<FunctionSpace> p1_space(const std::shared_ptr<dm::Mesh>& mesh, int bs)
{
  const auto ct = dm::cell_type_to_basix_type(mesh->topology().cell_type());
  const basix::FiniteElement e = basix::create_element(
      basix::element::family::P, ct, 1, basix::element::lagrange_variant::equispaced, false);
  return std::make_shared<FunctionSpace>(fem::create_functionspace(mesh, e, bs));
}

/// The two axes (mesh coordinates) in the plane of a load's face; a
/// beam's face has one (the first).
std::pair<int, int> face_axes(bool beam, const Load& l)
{
  const int normal = l.face[0] - 'x';
  int ax0 = 0, ax1 = 1;
  if (beam)
    ax0 = normal == 0 ? 1 : 0; // the face's one coordinate in mesh axes
  else
  {
    int k = 0;
    int axes[2] = {0, 1};
    for (int a = 0; a < 3; ++a)
      if (a != normal)
        axes[k++] = a;
    ax0 = axes[0];
    ax1 = axes[1];
  }
  return {ax0, ax1};
}

/// The part of a facet's area farea that lies inside load l's patch,
/// sampled on a 16 x 16 grid of the facet (64 points on a beam's edge).
double patch_share(const Load& l, std::span<const double> xg, std::span<const std::int32_t> nodes,
                   dm::CellType cell_type, bool beam, std::pair<int, int> axes, double farea)
{
  const auto [ax0, ax1] = axes;
  auto X = [&](std::size_t n, int d)
  { return xg[3 * static_cast<std::size_t>(nodes[n]) + static_cast<std::size_t>(d)]; };
  int inside = 0, total = 0;
  if (beam)
  {
    for (int i = 0; i < 64; ++i, ++total)
    {
      const double t = (i + 0.5) / 64;
      inside += l.contains((1 - t) * X(0, ax0) + t * X(1, ax0), 0.0, true) ? 1 : 0;
    }
    return farea * inside / total;
  }
  const bool quad = cell_type == dm::CellType::hexahedron;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j)
    {
      const double su = (i + 0.5) / 16, sv = (j + 0.5) / 16;
      double w[4];
      if (quad) // bilinear, dolfinx order 0 1 / 2 3
      {
        w[0] = (1 - su) * (1 - sv);
        w[1] = su * (1 - sv);
        w[2] = (1 - su) * sv;
        w[3] = su * sv;
      }
      else // the lower triangle of the unit square, mirrored
      {
        double uu = su, vv = sv;
        if (uu + vv > 1)
        {
          uu = 1 - uu;
          vv = 1 - vv;
        }
        w[0] = 1 - uu - vv;
        w[1] = uu;
        w[2] = vv;
        w[3] = 0;
      }
      double pa = 0, pb = 0;
      for (std::size_t n = 0; n < (quad ? 4u : 3u); ++n)
      {
        pa += w[n] * X(n, ax0);
        pb += w[n] * X(n, ax1);
      }
      inside += l.contains(pa, pb, false) ? 1 : 0;
      ++total;
    }
  return farea * inside / total;
}

/// Load li of the case onto lf: its facets, the traction of its force in
/// the cell behind each facet, and its part of the resultant (local).
void spread_load(MPI_Comm comm, const Case& c, std::size_t li, const dm::Mesh& mesh,
                 const std::vector<std::array<double, 3>>& cmid, double tol, LoadField& lf)
{
  const bool beam = c.structure == Structure::beam;
  const int tdim = mesh.topology().dim(), fdim = tdim - 1;
  const dm::CellType cell_type = mesh.topology().cell_type();
  std::span<const double> xg = mesh.geometry().x();
  const auto f2c = mesh.topology().connectivity(fdim, tdim);
  const std::int32_t nfacets_owned = mesh.topology().index_map(fdim)->size_local();
  const Load& l = c.loads[li];
  const auto [axis, value] = face_plane(c, l.face);
  const auto axes = face_axes(beam, l);
  const auto facets = face_facets(mesh, axis, value, tol);
  const auto geo = dm::entities_to_geometry(mesh, fdim, facets, false);
  const std::size_t nper = facets.empty() ? 0 : geo.size() / facets.size();
  std::vector<double> share(facets.size(), 0.0), farea(facets.size(), 0.0);
  double A = 0;
  for (std::size_t k = 0; k < facets.size(); ++k)
  {
    if (facets[k] >= nfacets_owned)
      continue;
    const std::span<const std::int32_t> nodes(geo.data() + k * nper, nper);
    farea[k] = facet_measure(xg, nodes, cell_type) * (beam ? c.width : 1.0);
    share[k] = patch_share(l, xg, nodes, cell_type, beam, axes, farea[k]);
    A += share[k];
  }
  A = allreduce_sum(comm, A);
  if (!(A > 0))
    throw InputError(
        fmt::format("{}: {}: the load patch covers no part of face {}'s mesh: it loads no "
                    "boundary",
                    c.file.string(), l.key, l.face));
  const auto F = l.force;
  const auto Fpeak = c.peak_force(l);
  for (std::size_t k = 0; k < facets.size(); ++k)
  {
    if (share[k] <= 0)
      continue;
    const std::int32_t f = facets[k];
    const auto ci = static_cast<std::size_t>(f2c->links(f)[0]);
    if (lf.cell_facet[ci] >= 0 && lf.cell_facet[ci] != f)
      throw InputError(
          fmt::format("{}: {} loads two faces of one cell (near x = {:.4g}, y = {:.4g}): the "
                      "screen's traction lives in the cell behind a facet; move the patch off "
                      "the corner",
                      c.file.string(), l.key, cmid[ci][0], cmid[ci][1]));
    lf.cell_facet[ci] = f;
    for (int d = 0; d < 3; ++d)
    {
      const double t = F[static_cast<std::size_t>(d)] * share[k] / (A * farea[k]);
      lf.traction[li][ci][static_cast<std::size_t>(d)] += t;
      lf.applied[static_cast<std::size_t>(d)] += Fpeak[static_cast<std::size_t>(d)] * share[k] / A;
    }
    lf.facets.push_back(f);
  }
}

// Loads: each force is spread uniformly over its patch. A facet of the
// face takes the share of the force that its overlap with the patch has
// of the patch's (meshed) area, uniformly over the facet: the resultant
// is exact on any mesh, and a patch smaller than a cell loads the cells
// it touches. The overlap is sampled on a 16 x 16 grid of each facet
// (64 points on a beam's edges). Facets are tagged 1; the traction lives
// in the cell behind each facet.
LoadField build_loads(MPI_Comm comm, const Case& c, const LaminateMesh& lm,
                      const std::vector<std::array<double, 3>>& cmid, double tol)
{
  const auto& mesh = lm.mesh;
  const int tdim = mesh->topology().dim();
  const std::int32_t ncells = mesh->topology().index_map(tdim)->size_local();
  LoadField lf;
  // Per load, per cell: the traction of the load's force (unscaled: the
  // history's factor multiplies it).
  lf.traction.assign(c.loads.size(), std::vector<std::array<double, 3>>(
                                         static_cast<std::size_t>(ncells), {0.0, 0.0, 0.0}));
  lf.cell_facet.assign(static_cast<std::size_t>(ncells), -1);
  for (std::size_t li = 0; li < c.loads.size(); ++li)
    spread_load(comm, c, li, *mesh, cmid, tol, lf);
  for (auto& v : lf.applied)
    v = allreduce_sum(comm, v);
  std::sort(lf.facets.begin(), lf.facets.end());
  lf.facets.erase(std::unique(lf.facets.begin(), lf.facets.end()), lf.facets.end());
  return lf;
}

/// Marking (docs/screen.md): the seeds of every ply and interface,
/// gathered on every rank, the region grown from them, and the result's
/// region parts, volumes and peaks. marker and seed flag every local cell.
class RegionMarker
{
public:
  RegionMarker(MPI_Comm comm, const Case& c, const LaminateMesh& lm, const CellFields& cf,
               double tol)
      : comm_(comm), c_(c), lm_(lm), cf_(cf), tol_(tol), beam_(c.structure == Structure::beam),
        nc_(cf.hi.size()), thr_(c.screen.threshold), nplies_(c.plies.size()), nif_(nplies_ - 1),
        want_h_(wants(Measure::hoffman)), want_vm_(wants(Measure::von_mises)),
        want_cs_(wants(Measure::chang_springer)), marker(nc_, 0), seed(nc_, 0)
  {
    MPI_Comm_rank(comm, &rank_);
  }

  /// Seeds per ply and per interface, gathered on every rank.
  void gather_seeds()
  {
    std::vector<std::vector<double>> ply_seed_xy(nplies_), if_seed_xy(nif_);
    for (std::size_t i = 0; i < nc_; ++i)
    {
      const auto j = static_cast<std::size_t>(lm_.ply_of_cell[i]);
      const Point2 p = inplane(i);
      if (ply_seed(i))
      {
        ply_seed_xy[j].push_back(p.x);
        ply_seed_xy[j].push_back(p.y);
      }
      if (interface_seed(i))
        for (std::size_t k = (j > 0 ? j - 1 : 0); k < std::min(j + 1, nif_); ++k)
          if (touches(i, k))
          {
            if_seed_xy[k].push_back(p.x);
            if_seed_xy[k].push_back(p.y);
          }
    }
    ply_seeds_.resize(nplies_);
    if_seeds_.resize(nif_);
    for (std::size_t j = 0; j < nplies_; ++j)
      ply_seeds_[j] = to_points(allgather(comm_, ply_seed_xy[j]));
    for (std::size_t k = 0; k < nif_; ++k)
      if_seeds_[k] = to_points(allgather(comm_, if_seed_xy[k]));
  }

  /// Regions: a cell of ply j is marked within reach of the seeds of ply
  /// j or of the interfaces above and below it.
  void grow()
  {
    ply_.assign(nplies_, {});
    if_.assign(nif_, {});
    for (std::size_t j = 0; j < nplies_; ++j)
      grow_ply(j);
  }

  void report(ScreenResult& res) const
  {
    for (std::size_t j = 0; j < nplies_; ++j)
    {
      std::vector<char> in(nc_, 0);
      for (std::size_t i = 0; i < nc_; ++i)
        in[i] = static_cast<std::size_t>(lm_.ply_of_cell[i]) == j;
      res.plies.push_back(region_part(j, want_vm_ && !want_h_ ? cf_.vmi : cf_.hi, in,
                                      ply_seeds_[j].size(), ply_[j]));
    }
    for (std::size_t k = 0; k < nif_; ++k)
    {
      std::vector<char> in(nc_, 0);
      for (std::size_t i = 0; i < nc_; ++i)
        in[i] = touches(i, k);
      res.interfaces.push_back(region_part(k, cf_.csi, in, if_seeds_[k].size(), if_[k]));
    }
    double vol = 0, mvol = 0;
    std::int64_t nmarked = 0;
    for (std::size_t i = 0; i < nc_; ++i)
    {
      vol += cf_.vol[i];
      if (marker[i] > 0)
      {
        mvol += cf_.vol[i];
        ++nmarked;
      }
    }
    res.volume = allreduce_sum(comm_, vol);
    res.marked_volume = allreduce_sum(comm_, mvol);
    res.cells_marked = allreduce_sum(comm_, nmarked);
    auto local_max = [](const std::vector<double>& v)
    { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
    res.peak_hoffman = allreduce_max(comm_, local_max(cf_.hi));
    res.peak_von_mises = allreduce_max(comm_, local_max(cf_.vmi));
    res.peak_chang_springer = allreduce_max(comm_, local_max(cf_.csi));
  }

private:
  /// The cells a ply's or an interface's region holds (local).
  struct Marked
  {
    std::vector<double> xy; ///< in-plane centroids
    double vol = 0;
    std::int64_t n = 0;
  };

  bool wants(Measure m) const
  {
    const auto& ms = c_.screen.measures;
    return std::find(ms.begin(), ms.end(), m) != ms.end();
  }
  Point2 inplane(std::size_t i) const { return {cf_.mid[i][0], beam_ ? 0.0 : cf_.mid[i][1]}; }
  /// Whether cell i touches interface k (the top of ply k).
  bool touches(std::size_t i, std::size_t k) const
  {
    const double z = c_.plies[k].z1;
    return std::abs(cf_.zlo[i] - z) < tol_ || std::abs(cf_.zhi[i] - z) < tol_;
  }
  bool ply_seed(std::size_t i) const
  {
    return (want_h_ && cf_.hi[i] >= thr_) || (want_vm_ && cf_.vmi[i] >= thr_);
  }
  bool interface_seed(std::size_t i) const { return want_cs_ && cf_.csi[i] >= thr_; }

  void grow_ply(std::size_t j)
  {
    const double reach = c_.screen.margin + 0.5 * lm_.cell_size;
    std::vector<std::size_t> idx;
    std::vector<Point2> pts;
    for (std::size_t i = 0; i < nc_; ++i)
      if (static_cast<std::size_t>(lm_.ply_of_cell[i]) == j)
      {
        idx.push_back(i);
        pts.push_back(inplane(i));
      }
    const auto by_ply = within_reach(pts, ply_seeds_[j], reach);
    std::vector<char> by_below(pts.size(), 0), by_above(pts.size(), 0);
    if (j > 0)
      by_below = within_reach(pts, if_seeds_[j - 1], reach);
    if (j < nif_)
      by_above = within_reach(pts, if_seeds_[j], reach);
    for (std::size_t a = 0; a < idx.size(); ++a)
    {
      const std::size_t i = idx[a];
      if (ply_seed(i) || interface_seed(i))
        seed[i] = 1;
      if (by_ply[a] || by_below[a] || by_above[a])
      {
        marker[i] = 1;
        add(ply_[j], pts[a], cf_.vol[i]);
      }
      // The interface region: the cells of the ply below it, within reach of its seeds.
      if (j < nif_ && by_above[a] && touches(i, j))
        add(if_[j], pts[a], cf_.vol[i]);
    }
  }
  static void add(Marked& m, const Point2& p, double vol)
  {
    m.xy.push_back(p.x);
    m.xy.push_back(p.y);
    m.vol += vol;
    ++m.n;
  }

  /// The largest of v over the cells `in` and the centroid of its cell
  /// (laminate axes), on every rank.
  std::pair<double, std::array<double, 3>> peak_where(const std::vector<double>& v,
                                                      const std::vector<char>& in) const
  {
    struct
    {
      double v;
      int r;
    } mine{-1, rank_}, best{};
    std::size_t at = 0;
    for (std::size_t i = 0; i < nc_; ++i)
      if (in[i] && v[i] > mine.v)
      {
        mine.v = v[i];
        at = i;
      }
    MPI_Allreduce(&mine, &best, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm_);
    std::array<double, 3> w = mine.v >= 0 ? cf_.mid[at] : std::array<double, 3>{0, 0, 0};
    if (beam_)
      w = {w[0], 0.0, w[1]};
    MPI_Bcast(w.data(), 3, MPI_DOUBLE, best.r, comm_);
    return std::pair{std::max(best.v, 0.0), w};
  }

  /// Points rounded to 1e-9 mm, sorted, without repeats.
  static std::vector<Point2> dedupe(std::vector<Point2> p)
  {
    for (auto& q : p)
    {
      q.x = std::round(q.x * 1e9) / 1e9;
      q.y = std::round(q.y * 1e9) / 1e9;
    }
    std::sort(p.begin(), p.end(),
              [](const Point2& l, const Point2& r) { return l.x != r.x ? l.x < r.x : l.y < r.y; });
    p.erase(std::unique(p.begin(), p.end(),
                        [](const Point2& l, const Point2& r) { return l.x == r.x && l.y == r.y; }),
            p.end());
    return p;
  }

  /// One ply's or interface's part of the region: its peak over the cells
  /// `in`, its seeds, and its marked cells gathered from every rank.
  RegionPart region_part(std::size_t index, const std::vector<double>& values,
                         const std::vector<char>& in, std::size_t seeds, const Marked& m) const
  {
    const double link = 1.5 * lm_.cell_size;
    RegionPart rp;
    rp.index = static_cast<int>(index);
    std::tie(rp.peak, rp.where) = peak_where(values, in);
    rp.seeds = static_cast<std::int64_t>(seeds);
    rp.marked = allreduce_sum(comm_, m.n);
    rp.marked_volume = allreduce_sum(comm_, m.vol);
    rp.cells = dedupe(to_points(allgather(comm_, m.xy)));
    rp.boxes = cluster_boxes(rp.cells, link, 0.5 * lm_.cell_size);
    return rp;
  }

  MPI_Comm comm_;
  const Case& c_;
  const LaminateMesh& lm_;
  const CellFields& cf_;
  const double tol_;
  const bool beam_;
  const std::size_t nc_;
  const double thr_;
  const std::size_t nplies_, nif_;
  const bool want_h_, want_vm_, want_cs_;
  int rank_ = 0;
  std::vector<std::vector<Point2>> ply_seeds_, if_seeds_;
  std::vector<Marked> ply_, if_; ///< per ply, per interface

public:
  std::vector<double> marker, seed;
};

/// Assemble the bilinear form a into A with the supports' rows and
/// columns zero and 1 on their diagonal.
void assemble_operator(Mat A, const fem::Form<double>& a, const FunctionSpace& V,
                       const std::vector<std::shared_ptr<const fem::DirichletBC<double>>>& bcs)
{
  MatZeroEntries(A);
  fem::assemble_matrix(dolfinx::la::petsc::Matrix::set_block_fn(A, ADD_VALUES), a, bcs);
  MatAssemblyBegin(A, MAT_FLUSH_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FLUSH_ASSEMBLY);
  fem::set_diagonal<double>(dolfinx::la::petsc::Matrix::set_fn(A, INSERT_VALUES), V, bcs);
  MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY);
}

/// Newmark's average acceleration parameters.
constexpr double newmark_beta = 0.25, newmark_gamma = 0.5;

double seconds(std::chrono::steady_clock::time_point from, std::chrono::steady_clock::time_point to)
{
  return std::chrono::duration<double>(to - from).count();
}

} // namespace

ScreenProblem::ScreenProblem(MPI_Comm comm, const Case& c, const RunOptions& opt)
    : comm_(comm), case_(c), opt_(opt), beam_(c.structure == Structure::beam), nv_(beam_ ? 3 : 6),
      gdim_(beam_ ? 2 : 3), dynamic_(c.screen.mode == "newmark")
{
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &nranks_);
  talk_ = opt.verbose && rank_ == 0;
  create_spaces();
  create_laws();
  measure_cells();
  create_supports();
  create_loads();
  create_forms();
  create_linear_solver();
  check_reference_force();
  locate_probes();
  res_.ranks = nranks_;
  res_.applied_force = loads_.applied;
  res_.dofs = static_cast<std::int64_t>(imap_->size_global()) * bs_;
  res_.cells = static_cast<std::int64_t>(mesh_->topology().index_map(tdim_)->size_global());
  if (talk_)
    fmt::print("fdem-screen: {} cells, {} unknowns, {} rank(s), {} load step(s)\n", res_.cells,
               res_.dofs, nranks_, case_.screen.steps);
  open_output();
  const std::size_t nc = static_cast<std::size_t>(ncells_);
  cells_.hi.assign(nc, 0);
  cells_.vmi.assign(nc, 0);
  cells_.csi.assign(nc, 0);
  cells_.kap.assign(nc, 0);
  create_newmark();
}

ScreenProblem::~ScreenProblem()
{
  VecDestroy(&acc_p_);
  VecDestroy(&Macc_p_);
  VecDestroy(&b_p_);
  VecDestroy(&du_p_);
  if (near_null_)
    MatNullSpaceDestroy(&near_null_);
}

/// Mesh, spaces, functions.
void ScreenProblem::create_spaces()
{
  lm_ = build_mesh(comm_, case_);
  mesh_ = lm_.mesh;
  tdim_ = mesh_->topology().dim();
  fdim_ = tdim_ - 1;
  const FormSet fs = forms_for(case_.screen.cell);
  V_ = std::make_shared<FunctionSpace>(fem::create_functionspace(fs.residual_space, "v", mesh_));
  Sq_ =
      std::make_shared<FunctionSpace>(fem::create_functionspace(fs.residual_space, "sigma", mesh_));
  Tq_ = std::make_shared<FunctionSpace>(
      fem::create_functionspace(fs.jacobian_space, "tangent", mesh_));
  Td_ = std::make_shared<FunctionSpace>(
      fem::create_functionspace(fs.residual_space, "traction", mesh_));
  u_ = std::make_shared<Function>(V_);
  sigma_ = std::make_shared<Function>(Sq_);
  tangent_ = std::make_shared<Function>(Tq_);
  traction_ = std::make_shared<Function>(Td_);
  u_->name = "displacement";

  ncells_ = mesh_->topology().index_map(tdim_)->size_local();
  const auto& qdofmap = *Sq_->dofmap();
  nq_ = qdofmap.cell_dofs(0).size();
  if (qdofmap.bs() != nv_ || Tq_->dofmap()->bs() != nv_ * nv_)
    throw std::runtime_error(
        fmt::format("fdem-screen: quadrature spaces of block size {} and {}, expected {} and {}",
                    qdofmap.bs(), Tq_->dofmap()->bs(), nv_, nv_ * nv_));
}

/// Laws per ply, committed and trial states per point.
void ScreenProblem::create_laws()
{
  for (const auto& p : case_.plies)
  {
    const auto& m = case_.materials.at(p.material);
    const PlasticityOf* pl = case_.plasticity_of(p.material);
    PointLaw law = make_law(m, p.angle, pl ? pl->yield : 0.0, pl ? pl->hardening : 0.0, nv_);
    law.plastic = case_.screen.plasticity;
    laws_.push_back(law);
  }
  const std::size_t npts = static_cast<std::size_t>(ncells_) * nq_;
  state_.assign(npts, PointState{});
  trial_.assign(npts, PointState{});
  stress_.assign(npts * static_cast<std::size_t>(nv_), 0.0);
}

/// Cell geometry: centroids, volumes, z range.
void ScreenProblem::measure_cells()
{
  const auto& xdofmap = mesh_->geometry().dofmap();
  std::span<const double> xg = mesh_->geometry().x();
  const dm::CellType cell_type = mesh_->topology().cell_type();
  const int zax = lm_.normal_axis;
  const auto nc = static_cast<std::size_t>(ncells_);
  cells_.vol.resize(nc);
  cells_.zlo.resize(nc);
  cells_.zhi.resize(nc);
  cells_.mid.resize(nc);
  for (std::int32_t ci = 0; ci < ncells_; ++ci)
  {
    const auto nodes = xdofmap.links(ci);
    const auto i = static_cast<std::size_t>(ci);
    cells_.vol[i] = cell_measure(xg, nodes, cell_type) *
                    (beam_ ? case_.width : 1.0); // a beam's cells: area x width
    std::array<double, 3> m{0, 0, 0};
    cells_.zlo[i] = 1e300;
    cells_.zhi[i] = -1e300;
    for (auto n : nodes)
    {
      for (int d = 0; d < 3; ++d)
        m[static_cast<std::size_t>(d)] +=
            xg[3 * static_cast<std::size_t>(n) + static_cast<std::size_t>(d)];
      const double z = xg[3 * static_cast<std::size_t>(n) + static_cast<std::size_t>(zax)];
      cells_.zlo[i] = std::min(cells_.zlo[i], z);
      cells_.zhi[i] = std::max(cells_.zhi[i], z);
    }
    for (auto& v : m)
      v /= static_cast<double>(nodes.size());
    cells_.mid[i] = m;
  }
  tol_ = 1e-6 * std::max({case_.length, case_.width, case_.thickness});
}

/// Supports: one homogeneous condition per face and component.
void ScreenProblem::create_supports()
{
  mesh_->topology_mutable().create_connectivity(fdim_, tdim_);
  for (const auto& sp : case_.supports)
  {
    const auto [axis, value] = face_plane(case_, sp.face);
    const auto facets = face_facets(*mesh_, axis, value, tol_);
    for (int comp = 0; comp < 3; ++comp)
    {
      if (!sp.fixed[static_cast<std::size_t>(comp)])
        continue;
      const int mc = beam_ && comp == 2 ? 1 : comp;
      auto Vc = V_->sub({mc});
      auto dofs = fem::locate_dofs_topological(*Vc, fdim_, facets);
      bcs_.push_back(std::make_shared<fem::DirichletBC<double>>(0.0, std::move(dofs), Vc));
    }
  }
}

/// The loads on the mesh, the tags of their facets and the envelope.
void ScreenProblem::create_loads()
{
  loads_ = build_loads(comm_, case_, lm_, cells_.mid, tol_);
  facet_tags_ = std::make_shared<dm::MeshTags<std::int32_t>>(
      mesh_, fdim_, std::vector<std::int32_t>(loads_.facets),
      std::vector<std::int32_t>(loads_.facets.size(), 1));
  // The envelope: each load at its history's largest |factor|.
  peak_factor_.resize(case_.loads.size());
  for (std::size_t li = 0; li < case_.loads.size(); ++li)
  {
    const auto& f = case_.loads[li].history.values();
    peak_factor_[li] = f.empty() ? 1.0 : 0.0;
    for (double v : f)
      peak_factor_[li] = std::max(peak_factor_[li], std::abs(v));
  }
}

void ScreenProblem::set_traction(const std::vector<double>& factor)
{
  auto x = traction_->x()->mutable_array();
  std::fill(x.begin(), x.end(), 0.0);
  const auto& dm_t = *Td_->dofmap();
  for (std::int32_t ci = 0; ci < ncells_; ++ci)
  {
    if (loads_.cell_facet[static_cast<std::size_t>(ci)] < 0)
      continue;
    double t[3] = {0, 0, 0};
    for (std::size_t li = 0; li < case_.loads.size(); ++li)
      for (int d = 0; d < 3; ++d)
        t[d] += factor[li] *
                loads_.traction[li][static_cast<std::size_t>(ci)][static_cast<std::size_t>(d)];
    const auto dof =
        static_cast<std::size_t>(dm_t.cell_dofs(ci)[0]) * static_cast<std::size_t>(gdim_);
    x[dof] = t[0];
    x[dof + 1] = beam_ ? t[2] : t[1];
    if (!beam_)
      x[dof + 2] = t[2];
  }
}

std::vector<double> ScreenProblem::scaled(double k) const
{
  std::vector<double> f(peak_factor_);
  for (auto& v : f)
    v *= k;
  return f;
}

std::vector<double> ScreenProblem::history_factors(double t) const
{
  std::vector<double> f(case_.loads.size());
  for (std::size_t li = 0; li < case_.loads.size(); ++li)
    f[li] = case_.loads[li].history(t);
  return f;
}

/// Forms and the strain expression.
void ScreenProblem::create_forms()
{
  const FormSet fs = forms_for(case_.screen.cell);
  const std::map<dolfinx::fem::IntegralType, const dm::MeshTags<int>*> subdomains = {
      {fem::IntegralType::exterior_facet, facet_tags_.get()}};
  Fform_ = std::make_shared<fem::Form<double>>(fem::create_form<double>(
      *fs.residual, {V_}, {{"sigma", sigma_}, {"traction", traction_}}, {}, subdomains));
  Jform_ = std::make_shared<fem::Form<double>>(
      fem::create_form<double>(*fs.jacobian, {V_, V_}, {{"tangent", tangent_}}, {}, {}));
  Wform_ = std::make_shared<fem::Form<double>>(fem::create_form<double>(
      *fs.work, {}, {{"traction", traction_}, {"u", u_}}, {}, subdomains, mesh_));
  strain_expr_.emplace(fem::create_expression<double>(*fs.strain, {{"u", u_}}, {}, mesh_));
  all_cells_.resize(static_cast<std::size_t>(ncells_));
  std::iota(all_cells_.begin(), all_cells_.end(), 0);
  strain_ = xt::xtensor<double, 2>(
      {static_cast<std::size_t>(ncells_), nq_ * static_cast<std::size_t>(nv_)});
}

void ScreenProblem::update_points()
{
  strain_expr_->eval(std::span<const std::int32_t>(all_cells_), strain_);
  auto sx = sigma_->x()->mutable_array();
  auto tx = tangent_->x()->mutable_array();
  failed_points_ = 0;
  plastic_points_ = 0;
  const auto& qdm = *Sq_->dofmap();
  const auto& tdm = *Tq_->dofmap();
  const std::size_t nvs = static_cast<std::size_t>(nv_);
  for (std::int32_t ci = 0; ci < ncells_; ++ci)
  {
    const auto i = static_cast<std::size_t>(ci);
    const PointLaw& law = laws_[static_cast<std::size_t>(lm_.ply_of_cell[i])];
    const auto sd = qdm.cell_dofs(ci);
    const auto td = tdm.cell_dofs(ci);
    for (std::size_t q = 0; q < nq_; ++q)
    {
      const std::size_t k = i * nq_ + q;
      double* s = &stress_[k * nvs];
      double tan[36];
      const PointResult r = return_map(law, &strain_(i, q * nvs), state_[k], trial_[k], s, tan);
      if (!r.converged)
        ++failed_points_;
      if (r.plastic)
        ++plastic_points_;
      std::copy_n(s, nvs, &sx[static_cast<std::size_t>(sd[q]) * nvs]);
      std::copy_n(tan, nvs * nvs, &tx[static_cast<std::size_t>(td[q]) * nvs * nvs]);
    }
  }
}

/// The tangent matrix, the vectors and the Krylov solver with its defaults
/// by [screen] linear_solver; any -screen_* PETSc option given on the
/// command line or in PETSC_OPTIONS wins.
void ScreenProblem::create_linear_solver()
{
  A_.emplace(fem::petsc::create_matrix(*Jform_), false);
  MatSetOption(A_->mat(), MAT_SYMMETRIC, PETSC_TRUE);
  MatSetOption(A_->mat(), MAT_SYMMETRY_ETERNAL, PETSC_TRUE);
  imap_ = V_->dofmap()->index_map;
  bs_ = V_->dofmap()->index_map_bs();
  b_.emplace(imap_, bs_);
  du_.emplace(imap_, bs_);
  b_p_ = dolfinx::la::petsc::create_vector_wrap(*b_);
  du_p_ = dolfinx::la::petsc::create_vector_wrap(*du_);
  ksp_.emplace(comm_);
  auto fallback = [](const char* name, const char* value)
  {
    PetscBool set = PETSC_FALSE;
    PetscOptionsHasName(nullptr, nullptr, name, &set);
    if (!set)
      PetscOptionsSetValue(nullptr, name, value);
  };
  if (case_.screen.linear_solver == "direct")
  {
    fallback("-screen_ksp_type", "preonly");
    fallback("-screen_pc_type",
             "cholesky"); // the consistent tangent of associative plasticity is symmetric
    // CHOLMOD (supernodal, serial) is about 20% faster than MUMPS with
    // Debian's PORD ordering on one rank; MUMPS on several.
    fallback("-screen_pc_factor_mat_solver_type", nranks_ == 1 ? "cholmod" : "mumps");
  }
  else
  {
    fallback("-screen_ksp_type", "cg");
    fallback("-screen_pc_type", "gamg");
    fallback("-screen_ksp_rtol", "1e-10");
  }
  if (case_.screen.linear_solver == "iterative")
    set_near_null_space();
  ksp_->set_options_prefix("screen_");
  ksp_->set_from_options();
}

/// The rigid body modes as the near null space of the iterative solver's
/// algebraic multigrid (translations and rotations at the dof
/// coordinates), owned PETSc vectors (not wraps: GAMG keeps them).
void ScreenProblem::set_near_null_space()
{
  const std::vector<double> xd = V_->tabulate_dof_coordinates(false);
  const std::int32_t nown = imap_->size_local();
  const int nmodes = beam_ ? 3 : 6;
  std::vector<Vec> modes(static_cast<std::size_t>(nmodes));
  for (int k = 0; k < nmodes; ++k)
  {
    dolfinx::la::Vector<double> m(imap_, bs_);
    auto a = m.mutable_array();
    for (std::int32_t i = 0; i < nown; ++i)
    {
      const double* X = &xd[3 * static_cast<std::size_t>(i)];
      double* v = &a[static_cast<std::size_t>(i * bs_)];
      if (beam_)
      {
        if (k < 2)
          v[k] = 1;
        else
        {
          v[0] = -X[1];
          v[1] = X[0];
        }
      }
      else if (k < 3)
        v[k] = 1;
      else if (k == 3)
      {
        v[1] = -X[2];
        v[2] = X[1];
      }
      else if (k == 4)
      {
        v[0] = X[2];
        v[2] = -X[0];
      }
      else
      {
        v[0] = -X[1];
        v[1] = X[0];
      }
    }
    Vec w = dolfinx::la::petsc::create_vector_wrap(m);
    VecDuplicate(w, &modes[static_cast<std::size_t>(k)]);
    VecCopy(w, modes[static_cast<std::size_t>(k)]);
    VecDestroy(&w);
  }
  VecOrthonormalize_modes(modes);
  MatNullSpaceCreate(comm_, PETSC_FALSE, nmodes, modes.data(), &near_null_);
  MatSetNearNullSpace(A_->mat(), near_null_);
  for (auto& v : modes)
    VecDestroy(&v);
}

void ScreenProblem::assemble_residual()
{
  auto ba = b_->mutable_array();
  std::fill(ba.begin(), ba.end(), 0.0);
  fem::assemble_vector(ba, *Fform_);
  b_->scatter_rev(std::plus<double>());
  fem::set_bc(ba, bcs_);
}

void ScreenProblem::assemble_jacobian()
{
  assemble_operator(A_->mat(), *Jform_, *V_, bcs_);
}

/// The reference force: |F_ext| at the envelope.
void ScreenProblem::check_reference_force()
{
  set_traction(scaled(1.0));
  {
    auto sx = sigma_->x()->mutable_array();
    std::fill(sx.begin(), sx.end(), 0.0);
  }
  assemble_residual();
  fref_ = dolfinx::la::norm(*b_);
  if (!std::isfinite(fref_))
    throw InputError(fmt::format("{}: the loads' force on the mesh is not finite (|F| = {:g}): a "
                                 "force or a length is out of range",
                                 case_.file.string(), fref_));
  if (!(fref_ > 0))
    throw InputError(
        fmt::format("{}: the loads give no force on the free degrees of freedom (every loaded "
                    "node is held by a support)",
                    case_.file.string()));
}

/// Probes: the nearest dof of V (owned), its owner rank.
void ScreenProblem::locate_probes()
{
  const std::vector<double> dofx =
      opt_.probes.empty() ? std::vector<double>() : V_->tabulate_dof_coordinates(false);
  const std::int32_t nowned = imap_->size_local();
  for (const auto& p : opt_.probes)
  {
    const double q[3] = {p[0], beam_ ? p[2] : p[1], beam_ ? 0.0 : p[2]};
    struct
    {
      double d;
      int r;
    } best{1e300, rank_}, gbest{};
    std::int32_t blk = -1;
    for (std::int32_t k = 0; k < nowned; ++k)
    {
      const double d = std::hypot(dofx[3 * static_cast<std::size_t>(k)] - q[0],
                                  dofx[3 * static_cast<std::size_t>(k) + 1] - q[1],
                                  dofx[3 * static_cast<std::size_t>(k) + 2] - q[2]);
      if (d < best.d)
      {
        best.d = d;
        blk = k;
      }
    }
    MPI_Allreduce(&best, &gbest, 1, MPI_DOUBLE_INT, MPI_MINLOC, comm_);
    probes_.push_back({gbest.r, gbest.r == rank_ ? blk : -1});
  }
}

std::vector<std::array<double, 3>> ScreenProblem::probe_values() const
{
  std::vector<std::array<double, 3>> out;
  const auto ux = u_->x()->array();
  for (const auto& pr : probes_)
  {
    double v[3] = {0, 0, 0};
    if (pr.owner == rank_)
    {
      const auto k = static_cast<std::size_t>(pr.block) * static_cast<std::size_t>(gdim_);
      v[0] = ux[k];
      if (beam_)
        v[2] = ux[k + 1];
      else
      {
        v[1] = ux[k + 1];
        v[2] = ux[k + 2];
      }
    }
    MPI_Bcast(v, 3, MPI_DOUBLE, pr.owner, comm_);
    out.push_back({v[0], v[1], v[2]});
  }
  return out;
}

/// Output: a temporary folder renamed into place when complete.
void ScreenProblem::open_output()
{
  if (opt_.out_dir.empty())
    return;
  tmp_dir_ = opt_.out_dir / ".screen.part";
  if (rank_ == 0)
  {
    std::filesystem::create_directories(opt_.out_dir);
    std::filesystem::remove_all(tmp_dir_);
    std::filesystem::create_directories(tmp_dir_);
  }
  MPI_Barrier(comm_);
  xdmf_ = std::make_unique<dolfinx::io::XDMFFile>(comm_, tmp_dir_ / "screen.xdmf", "w");
  xdmf_->write_mesh(*mesh_);
  u1_ = std::make_shared<Function>(p1_space(mesh_, gdim_));
  u1_->name = "displacement";
}

void ScreenProblem::envelope_indices(StepRecord& rec)
{
  double pk = 0, pcs = 0, pvol = 0;
  const auto& itf = case_.interface;
  for (std::size_t i = 0; i < static_cast<std::size_t>(ncells_); ++i)
  {
    const PointLaw& law = laws_[static_cast<std::size_t>(lm_.ply_of_cell[i])];
    double h = 0, cs = 0;
    for (std::size_t q = 0; q < nq_; ++q)
    {
      const double* sg = &stress_[(i * nq_ + q) * static_cast<std::size_t>(nv_)];
      h = std::max(h, failure_index(law, sg));
      cells_.vmi[i] = std::max(cells_.vmi[i], von_mises(nv_, sg) / law.f_ref);
      if (itf.normal > 0)
        cs = std::max(cs, chang_springer_index(nv_, sg, itf.normal, itf.shear));
      cells_.kap[i] = std::max(cells_.kap[i], state_[i * nq_ + q].kappa);
    }
    cells_.hi[i] = std::max(cells_.hi[i], h);
    cells_.csi[i] = std::max(cells_.csi[i], cs);
    pk = std::max(pk, h);
    pcs = std::max(pcs, cs);
    if (cells_.kap[i] > 0)
      pvol += cells_.vol[i];
  }
  rec.peak_ply_index = allreduce_max(comm_, pk);
  rec.peak_interlaminar = allreduce_max(comm_, pcs);
  rec.plastic_volume = allreduce_sum(comm_, pvol);
}

/// Newmark (average acceleration, beta = 1/4, gamma = 1/2: unconditionally
/// stable, no numerical damping): the mass matrix, consistent; the state
/// u_n, v_n, a_n; R = F_int(u) - F_ext(t) + M a(u) with a(u) = c0 (u -
/// u_n) - c1 v_n - c2 a_n, and the tangent K_t + c0 M.
void ScreenProblem::create_newmark()
{
  const FormSet fs = forms_for(case_.screen.cell);
  dt_ = case_.screen.time_step;
  c0_ = dynamic_ ? 1.0 / (newmark_beta * dt_ * dt_) : 0.0;
  c1_ = dynamic_ ? 1.0 / (newmark_beta * dt_) : 0.0;
  c2_ = 1.0 / (2 * newmark_beta) - 1.0;
  for (auto* v : {&un_, &vn_, &an_, &acc_, &Macc_})
    v->emplace(imap_, bs_);
  acc_p_ = dolfinx::la::petsc::create_vector_wrap(*acc_);
  Macc_p_ = dolfinx::la::petsc::create_vector_wrap(*Macc_);
  if (!dynamic_)
    return;
  auto Dq =
      std::make_shared<FunctionSpace>(fem::create_functionspace(fs.mass_space, "density", mesh_));
  auto rho = std::make_shared<Function>(Dq);
  auto rx = rho->x()->mutable_array();
  for (std::int32_t ci = 0; ci < ncells_; ++ci)
    rx[static_cast<std::size_t>(Dq->dofmap()->cell_dofs(ci)[0])] =
        case_.materials
            .at(case_.plies[static_cast<std::size_t>(lm_.ply_of_cell[static_cast<std::size_t>(ci)])]
                    .material)
            .rho;
  rho->x()->scatter_fwd();
  Mform_ = std::make_shared<fem::Form<double>>(
      fem::create_form<double>(*fs.mass, {V_, V_}, {{"density", rho}}, {}, {}));
  M_.emplace(fem::petsc::create_matrix(*Mform_), false);
  assemble_operator(M_->mat(), *Mform_, *V_, bcs_);
}

void ScreenProblem::inertia_residual()
{
  // acc = a(u); b += M acc (owned rows), then the supports' rows zero.
  const auto ux = u_->x()->array();
  auto ac = acc_->mutable_array();
  const auto uo = un_->array(), vo = vn_->array(), ao = an_->array();
  for (std::size_t k = 0; k < ac.size(); ++k)
    ac[k] = c0_ * (ux[k] - uo[k]) - c1_ * vo[k] - c2_ * ao[k];
  MatMult(M_->mat(), acc_p_, Macc_p_);
  auto ba = b_->mutable_array();
  const auto ma = Macc_->array();
  const std::size_t nlocal = static_cast<std::size_t>(imap_->size_local() * bs_);
  for (std::size_t k = 0; k < nlocal; ++k)
    ba[k] += ma[k];
  fem::set_bc(ba, bcs_);
}

void ScreenProblem::correct(const std::string& where)
{
  // The tangent is reassembled and refactorised unless it is the
  // elastic one already factorised (no point plastic, now or then).
  const bool elastic = allreduce_sum(comm_, static_cast<double>(plastic_points_)) == 0;
  const auto t0 = Clock::now();
  if (!(elastic && elastic_factorised_))
  {
    assemble_jacobian();
    if (dynamic_)
      MatAXPY(A_->mat(), c0_, M_->mat(), SUBSET_NONZERO_PATTERN);
    ksp_->set_operator(A_->mat());
    elastic_factorised_ = elastic;
    ++factorisations_;
  }
  const auto t1 = Clock::now();
  t_jacobian_ += seconds(t0, t1);
  try
  {
    ksp_->solve(du_p_, b_p_);
  }
  catch (const std::runtime_error& e)
  {
    throw InputError(
        fmt::format("{}: the tangent is singular at {} ({}): the [[supports]] likely leave a "
                    "rigid-body motion free (every direction and rotation must be held)",
                    case_.file.string(), where, e.what()));
  }
  {
    KSPConvergedReason reason;
    KSPGetConvergedReason(ksp_->ksp(), &reason);
    if (reason < 0)
      throw std::runtime_error(fmt::format("{}: the linear solver failed at {} (PETSc reason {})",
                                           case_.file.string(), where, static_cast<int>(reason)));
  }
  t_solve_ += seconds(t1, Clock::now());
  du_->scatter_fwd();
  auto ux = u_->x()->mutable_array();
  const auto da = du_->array();
  for (std::size_t k = 0; k < ux.size(); ++k)
    ux[k] -= da[k];
}

void ScreenProblem::newton(StepRecord& rec, const std::string& where)
{
  const auto& st = case_.screen;
  bool converged = false;
  double rnorm = 0;
  for (int it = 0; it <= st.max_iterations; ++it)
  {
    auto t0 = Clock::now();
    update_points();
    auto t1 = Clock::now();
    t_points_ += seconds(t0, t1);
    const int bad = static_cast<int>(allreduce_sum(comm_, static_cast<double>(failed_points_)));
    t0 = Clock::now();
    assemble_residual();
    if (dynamic_)
      inertia_residual();
    rnorm = dolfinx::la::norm(*b_) / fref_;
    t_residual_ += seconds(t0, Clock::now());
    if (!std::isfinite(rnorm))
      throw std::runtime_error(
          fmt::format("{}: the Newton iteration diverged at {} (iteration {}): non-finite "
                      "residual",
                      case_.file.string(), where, it));
    if (rnorm <= st.tolerance && bad == 0)
    {
      converged = true;
      rec.iterations = it;
      break;
    }
    if (it == st.max_iterations)
      break;
    correct(where);
  }
  rec.residual = rnorm;
  if (!converged)
    throw std::runtime_error(
        fmt::format("{}: Newton did not converge at {}: residual {:.3g} after {} iterations "
                    "(tolerance {:.3g}); the load may exceed the laminate's limit load "
                    "(perfect plasticity), or use more [screen] steps (a smaller time_step)",
                    case_.file.string(), where, rnorm, st.max_iterations, st.tolerance));
  state_ = trial_;
}

void ScreenProblem::finish_step(StepRecord& rec, int step, double out_time)
{
  rec.probe_u = probe_values();
  // (2D forms are per unit thickness: a beam's section has width W.)
  rec.external_work =
      allreduce_sum(comm_, fem::assemble_scalar(*Wform_)) * (beam_ ? case_.width : 1.0);
  envelope_indices(rec);
  if (talk_)
    fmt::print("  step {:4d}  {} {:.4g}  Newton {:2d}  |R|/|F| {:.2e}  peak index {:.4f}  "
               "interlaminar {:.4f}\n",
               step, dynamic_ ? "t" : "factor", dynamic_ ? rec.time : rec.factor, rec.iterations,
               rec.residual, rec.peak_ply_index, rec.peak_interlaminar);
  res_.steps.push_back(rec);
  if (xdmf_)
  {
    u1_->interpolate(*u_);
    xdmf_->write_function(*u1_, out_time);
  }
}

void ScreenProblem::load_increment(int step)
{
  const int steps = case_.screen.steps;
  const double factor = static_cast<double>(step) / steps;
  set_traction(scaled(factor));
  StepRecord rec;
  rec.factor = factor;
  newton(rec, fmt::format("load factor {:.4g} (step {} of {})", factor, step, steps));
  finish_step(rec, step, factor);
}

void ScreenProblem::start_at_rest()
{
  set_traction(history_factors(0.0));
  update_points();
  assemble_residual(); // F_int(0) - F_ext(0) = -F_ext(0)
  dolfinx::la::petsc::KrylovSolver mksp(comm_);
  mksp.set_options_prefix("screen_mass_");
  PetscOptionsSetValue(nullptr, "-screen_mass_ksp_type", "preonly");
  PetscOptionsSetValue(nullptr, "-screen_mass_pc_type", "cholesky");
  PetscOptionsSetValue(nullptr, "-screen_mass_pc_factor_mat_solver_type", "mumps");
  mksp.set_from_options();
  mksp.set_operator(M_->mat());
  Vec an_p = dolfinx::la::petsc::create_vector_wrap(*an_);
  mksp.solve(an_p, b_p_);
  VecScale(an_p, -1.0);
  VecDestroy(&an_p);
  an_->scatter_fwd();
}

void ScreenProblem::newmark_step(int step, int nsteps)
{
  const double t = std::min(step * dt_, case_.screen.end_time + 0.5 * dt_);
  const auto f = history_factors(t);
  set_traction(f);
  StepRecord rec;
  rec.time = t;
  for (double v : f)
    rec.factor = std::max(rec.factor, std::abs(v));
  // Start from u_n (the predictor a = -c1 v_n - c2 a_n).
  std::copy(un_->array().begin(), un_->array().end(), u_->x()->mutable_array().begin());
  newton(rec, fmt::format("t = {:.4g} s (step {} of {})", t, step, nsteps));
  // a_{n+1}, v_{n+1}, u_n = u.
  {
    const auto ux = u_->x()->array();
    auto uo = un_->mutable_array();
    auto vo = vn_->mutable_array();
    auto ao = an_->mutable_array();
    for (std::size_t k = 0; k < uo.size(); ++k)
    {
      const double a1 = c0_ * (ux[k] - uo[k]) - c1_ * vo[k] - c2_ * ao[k];
      vo[k] += dt_ * ((1 - newmark_gamma) * ao[k] + newmark_gamma * a1);
      ao[k] = a1;
      uo[k] = ux[k];
    }
  }
  // Kinetic energy 1/2 v.M.v
  {
    auto ac = acc_->mutable_array();
    std::copy(vn_->array().begin(), vn_->array().end(), ac.begin());
    MatMult(M_->mat(), acc_p_, Macc_p_);
    rec.kinetic_energy =
        0.5 * dolfinx::la::inner_product(*vn_, *Macc_) * (beam_ ? case_.width : 1.0);
  }
  finish_step(rec, step, t);
}

void ScreenProblem::solve()
{
  if (!dynamic_)
    for (int step = 1; step <= case_.screen.steps; ++step)
      load_increment(step);
  else
  {
    start_at_rest();
    const auto nsteps = static_cast<int>(std::ceil(case_.screen.end_time / dt_ - 1e-9));
    for (int step = 1; step <= nsteps; ++step)
      newmark_step(step, nsteps);
  }
  if (talk_)
    fmt::print("  time: points {:.2f} s, residuals {:.2f} s, tangents {:.2f} s, linear solves "
               "{:.2f} s ({} "
               "factorisation(s))\n",
               t_points_, t_residual_, t_jacobian_, t_solve_, factorisations_);
}

void ScreenProblem::mark()
{
  mark(case_.screen.threshold);
}

void ScreenProblem::mark(double threshold)
{
  case_.screen.threshold = threshold;
  res_.plies.clear();
  res_.interfaces.clear();
  RegionMarker m(comm_, case_, lm_, cells_, tol_);
  m.gather_seeds();
  m.grow();
  m.report(res_);
  marker_ = std::move(m.marker);
  seed_ = std::move(m.seed);
  res_.wall_time = seconds(t_start_, Clock::now());
  res_.summary = summary_text(case_, res_);
}

void ScreenProblem::write_cells(const std::shared_ptr<const FunctionSpace>& D0,
                                const std::string& name, const std::vector<double>& v, double time)
{
  const auto& ddm = *D0->dofmap();
  Function f(D0);
  f.name = name;
  auto x = f.x()->mutable_array();
  for (std::int32_t ci = 0; ci < ncells_; ++ci)
    x[static_cast<std::size_t>(ddm.cell_dofs(ci)[0])] = v[static_cast<std::size_t>(ci)];
  f.x()->scatter_fwd();
  xdmf_->write_function(f, time);
}

void ScreenProblem::write_output()
{
  if (!xdmf_)
    return;
  // The cell fields at the last output time (the envelope's factor 1, or
  // the dynamic run's end).
  const double field_time = dynamic_ ? res_.steps.back().time : 1.0;
  const std::shared_ptr<const FunctionSpace> D0 = dg_space(mesh_, 1);
  std::vector<double> plyv(static_cast<std::size_t>(ncells_));
  for (std::size_t i = 0; i < plyv.size(); ++i)
    plyv[i] = lm_.ply_of_cell[i];
  write_cells(D0, "ply", plyv, field_time);
  write_cells(D0, "hoffman_index", cells_.hi, field_time);
  write_cells(D0, "von_mises_index", cells_.vmi, field_time);
  write_cells(D0, "interlaminar_index", cells_.csi, field_time);
  write_cells(D0, "plastic_strain", cells_.kap, field_time);
  write_cells(D0, "seed", seed_, field_time);
  write_cells(D0, "marker", marker_, field_time);
  // The region as cell tags (dolfinx MeshTags, a grid of its own): the
  // marked cells, tagged with their ply number from 1. Only when some
  // cell is marked: HDF5's collective write of an empty set fails.
  if (res_.cells_marked > 0)
  {
    std::vector<std::int32_t> cells, values;
    for (std::int32_t ci = 0; ci < ncells_; ++ci)
      if (marker_[static_cast<std::size_t>(ci)] > 0)
      {
        cells.push_back(ci);
        values.push_back(lm_.ply_of_cell[static_cast<std::size_t>(ci)] + 1);
      }
    dm::MeshTags<std::int32_t> tags(mesh_, tdim_, std::move(cells), std::move(values));
    tags.name = "region";
    xdmf_->write_meshtags(tags, "/Xdmf/Domain/Grid[@Name='mesh']/Geometry");
  }
  xdmf_->close();
  xdmf_.reset();
  MPI_Barrier(comm_);
  if (rank_ == 0)
  {
    write_region_files(tmp_dir_, case_, res_, lm_.cell_size);
    // h5 first, so that an xdmf never points at a missing file.
    for (const char* name :
         {"screen.h5", "screen.xdmf", "screen_history.csv", "region.json", "summary.txt"})
      std::filesystem::rename(tmp_dir_ / name, opt_.out_dir / name);
    std::filesystem::remove_all(tmp_dir_);
  }
  MPI_Barrier(comm_);
}

ScreenResult run_screen(MPI_Comm comm, const Case& c, const RunOptions& opt)
{
  ScreenProblem p(comm, c, opt);
  p.solve();
  p.mark();
  p.write_output();
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (opt.verbose && rank == 0)
    fmt::print("{}\n", p.result().summary);
  return p.result();
}

} // namespace fdem::screen
