#include "analysis.h"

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

/// The loads on the mesh (docs/screen.md): the tagged facets, the traction
/// of each load's force per cell (unscaled), the facet each loaded cell
/// carries, and the resultant at the envelope.
struct LoadField
{
  std::vector<std::int32_t> facets;                         ///< sorted, unique
  std::vector<std::vector<std::array<double, 3>>> traction; ///< [load][cell]
  std::vector<std::int32_t> cell_facet;                     ///< -1: no loaded facet
  std::array<double, 3> applied{0, 0, 0};
};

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
  const bool beam = c.structure == Structure::beam;
  const int tdim = mesh->topology().dim(), fdim = tdim - 1;
  const dm::CellType cell_type = mesh->topology().cell_type();
  const std::int32_t ncells = mesh->topology().index_map(tdim)->size_local();
  std::span<const double> xg = mesh->geometry().x();
  std::vector<std::int32_t> load_facets;
  // Per load, per cell: the traction of the load's force (unscaled: the
  // history's factor multiplies it).
  std::vector<std::vector<std::array<double, 3>>> cell_traction(
      c.loads.size(),
      std::vector<std::array<double, 3>>(static_cast<std::size_t>(ncells), {0.0, 0.0, 0.0}));
  std::vector<std::int32_t> cell_facet(static_cast<std::size_t>(ncells), -1);
  std::array<double, 3> applied{0, 0, 0};
  {
    const auto f2c = mesh->topology().connectivity(fdim, tdim);
    const std::int32_t nfacets_owned = mesh->topology().index_map(fdim)->size_local();
    for (std::size_t li = 0; li < c.loads.size(); ++li)
    {
      const Load& l = c.loads[li];
      const auto [axis, value] = face_plane(c, l.face);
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
      const auto facets = face_facets(*mesh, axis, value, tol);
      const auto geo = dm::entities_to_geometry(*mesh, fdim, facets, false);
      const std::size_t nper = facets.empty() ? 0 : geo.size() / facets.size();
      std::vector<double> share(facets.size(), 0.0), farea(facets.size(), 0.0);
      double A = 0;
      for (std::size_t k = 0; k < facets.size(); ++k)
      {
        if (facets[k] >= nfacets_owned)
          continue;
        const std::span<const std::int32_t> nodes(geo.data() + k * nper, nper);
        auto X = [&](std::size_t n, int d)
        { return xg[3 * static_cast<std::size_t>(nodes[n]) + static_cast<std::size_t>(d)]; };
        farea[k] = facet_measure(xg, nodes, cell_type) * (beam ? c.width : 1.0);
        int inside = 0, total = 0;
        if (beam)
        {
          for (int i = 0; i < 64; ++i, ++total)
          {
            const double t = (i + 0.5) / 64;
            inside += l.contains((1 - t) * X(0, ax0) + t * X(1, ax0), 0.0, true) ? 1 : 0;
          }
        }
        else
        {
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
        }
        share[k] = farea[k] * inside / total;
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
        if (cell_facet[ci] >= 0 && cell_facet[ci] != f)
          throw InputError(
              fmt::format("{}: {} loads two faces of one cell (near x = {:.4g}, y = {:.4g}): the "
                          "screen's traction lives in the cell behind a facet; move the patch off "
                          "the corner",
                          c.file.string(), l.key, cmid[ci][0], cmid[ci][1]));
        cell_facet[ci] = f;
        for (int d = 0; d < 3; ++d)
        {
          const double t = F[static_cast<std::size_t>(d)] * share[k] / (A * farea[k]);
          cell_traction[li][ci][static_cast<std::size_t>(d)] += t;
          applied[static_cast<std::size_t>(d)] += Fpeak[static_cast<std::size_t>(d)] * share[k] / A;
        }
        load_facets.push_back(f);
      }
    }
  }
  for (auto& v : applied)
    v = allreduce_sum(comm, v);
  std::sort(load_facets.begin(), load_facets.end());
  load_facets.erase(std::unique(load_facets.begin(), load_facets.end()), load_facets.end());
  return {std::move(load_facets), std::move(cell_traction), std::move(cell_facet), applied};
}

/// Marking (docs/screen.md): the seeds of every ply and interface,
/// gathered on every rank, the region grown from them, and the result's
/// region parts, volumes and peaks. Returns the marker and the seed flag of
/// every local cell.
std::pair<std::vector<double>, std::vector<double>>
mark_region(MPI_Comm comm, const Case& c, const LaminateMesh& lm,
            const std::vector<std::array<double, 3>>& cmid, const std::vector<double>& cvol,
            const std::vector<double>& zlo, const std::vector<double>& zhi,
            const std::vector<double>& hi, const std::vector<double>& vmi,
            const std::vector<double>& csi, double tol, ScreenResult& res)
{
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const auto& st = c.screen;
  const bool beam = c.structure == Structure::beam;
  const std::size_t nc = hi.size();
  auto wants = [&](Measure m)
  { return std::find(st.measures.begin(), st.measures.end(), m) != st.measures.end(); };
  const bool want_h = wants(Measure::hoffman), want_vm = wants(Measure::von_mises),
             want_cs = wants(Measure::chang_springer);
  // Seeds per ply and per interface, gathered on every rank.
  const double thr = st.threshold;
  const std::size_t nplies = c.plies.size();
  const std::size_t nif = nplies - 1;
  auto inplane = [&](std::size_t i) { return Point2{cmid[i][0], beam ? 0.0 : cmid[i][1]}; };
  auto touches = [&](std::size_t i, std::size_t k)
  {
    const double z = c.plies[k].z1;
    return std::abs(zlo[i] - z) < tol || std::abs(zhi[i] - z) < tol;
  };
  std::vector<std::vector<double>> ply_seed_xy(nplies), if_seed_xy(nif);
  for (std::size_t i = 0; i < nc; ++i)
  {
    const auto j = static_cast<std::size_t>(lm.ply_of_cell[i]);
    const Point2 p = inplane(i);
    if ((want_h && hi[i] >= thr) || (want_vm && vmi[i] >= thr))
    {
      ply_seed_xy[j].push_back(p.x);
      ply_seed_xy[j].push_back(p.y);
    }
    if (want_cs && csi[i] >= thr)
      for (std::size_t k = (j > 0 ? j - 1 : 0); k < std::min(j + 1, nif); ++k)
        if (touches(i, k))
        {
          if_seed_xy[k].push_back(p.x);
          if_seed_xy[k].push_back(p.y);
        }
  }
  std::vector<std::vector<Point2>> ply_seeds(nplies), if_seeds(nif);
  for (std::size_t j = 0; j < nplies; ++j)
    ply_seeds[j] = to_points(allgather(comm, ply_seed_xy[j]));
  for (std::size_t k = 0; k < nif; ++k)
    if_seeds[k] = to_points(allgather(comm, if_seed_xy[k]));

  // Regions: a cell of ply j is marked within reach of the seeds of ply j
  // or of the interfaces above and below it.
  const double reach = st.margin + 0.5 * lm.cell_size;
  std::vector<double> marker(nc, 0), seed(nc, 0);
  std::vector<std::vector<double>> ply_marked_xy(nplies), if_marked_xy(nif);
  std::vector<double> ply_marked_vol(nplies, 0), if_marked_vol(nif, 0);
  std::vector<std::int64_t> ply_marked_n(nplies, 0), if_marked_n(nif, 0);
  for (std::size_t j = 0; j < nplies; ++j)
  {
    std::vector<std::size_t> idx;
    std::vector<Point2> pts;
    for (std::size_t i = 0; i < nc; ++i)
      if (static_cast<std::size_t>(lm.ply_of_cell[i]) == j)
      {
        idx.push_back(i);
        pts.push_back(inplane(i));
      }
    const auto by_ply = within_reach(pts, ply_seeds[j], reach);
    std::vector<char> by_below(pts.size(), 0), by_above(pts.size(), 0);
    if (j > 0)
      by_below = within_reach(pts, if_seeds[j - 1], reach);
    if (j < nif)
      by_above = within_reach(pts, if_seeds[j], reach);
    for (std::size_t a = 0; a < idx.size(); ++a)
    {
      const std::size_t i = idx[a];
      if ((want_h && hi[i] >= thr) || (want_vm && vmi[i] >= thr) || (want_cs && csi[i] >= thr))
        seed[i] = 1;
      if (by_ply[a] || by_below[a] || by_above[a])
      {
        marker[i] = 1;
        ply_marked_xy[j].push_back(pts[a].x);
        ply_marked_xy[j].push_back(pts[a].y);
        ply_marked_vol[j] += cvol[i];
        ++ply_marked_n[j];
      }
      // The interface region: the cells of the ply below it, within reach of its seeds.
      if (j < nif && by_above[a] && touches(i, j))
      {
        if_marked_xy[j].push_back(pts[a].x);
        if_marked_xy[j].push_back(pts[a].y);
        if_marked_vol[j] += cvol[i];
        ++if_marked_n[j];
      }
    }
  }

  // Reports
  auto peak_where = [&](const std::vector<double>& v, const std::vector<char>& in)
  {
    struct
    {
      double v;
      int r;
    } mine{-1, rank}, best{};
    std::size_t at = 0;
    for (std::size_t i = 0; i < nc; ++i)
      if (in[i] && v[i] > mine.v)
      {
        mine.v = v[i];
        at = i;
      }
    MPI_Allreduce(&mine, &best, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm);
    std::array<double, 3> w = mine.v >= 0 ? cmid[at] : std::array<double, 3>{0, 0, 0};
    if (beam)
      w = {w[0], 0.0, w[1]};
    MPI_Bcast(w.data(), 3, MPI_DOUBLE, best.r, comm);
    return std::pair{std::max(best.v, 0.0), w};
  };
  auto dedupe = [](std::vector<Point2> p)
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
  };
  const double link = 1.5 * lm.cell_size;
  // One ply's or interface's part of the region: its peak over the cells
  // `in`, its seeds, and its marked cells gathered from every rank.
  auto region_part = [&](std::size_t index, const std::vector<double>& values,
                         const std::vector<char>& in, std::size_t seeds, std::int64_t marked,
                         double marked_vol, const std::vector<double>& xy)
  {
    RegionPart rp;
    rp.index = static_cast<int>(index);
    std::tie(rp.peak, rp.where) = peak_where(values, in);
    rp.seeds = static_cast<std::int64_t>(seeds);
    rp.marked = allreduce_sum(comm, marked);
    rp.marked_volume = allreduce_sum(comm, marked_vol);
    rp.cells = dedupe(to_points(allgather(comm, xy)));
    rp.boxes = cluster_boxes(rp.cells, link, 0.5 * lm.cell_size);
    return rp;
  };
  for (std::size_t j = 0; j < nplies; ++j)
  {
    std::vector<char> in(nc, 0);
    for (std::size_t i = 0; i < nc; ++i)
      in[i] = static_cast<std::size_t>(lm.ply_of_cell[i]) == j;
    res.plies.push_back(region_part(j, want_vm && !want_h ? vmi : hi, in, ply_seeds[j].size(),
                                    ply_marked_n[j], ply_marked_vol[j], ply_marked_xy[j]));
  }
  for (std::size_t k = 0; k < nif; ++k)
  {
    std::vector<char> in(nc, 0);
    for (std::size_t i = 0; i < nc; ++i)
      in[i] = touches(i, k);
    res.interfaces.push_back(region_part(k, csi, in, if_seeds[k].size(), if_marked_n[k],
                                         if_marked_vol[k], if_marked_xy[k]));
  }
  double vol = 0, mvol = 0;
  std::int64_t nmarked = 0;
  for (std::size_t i = 0; i < nc; ++i)
  {
    vol += cvol[i];
    if (marker[i] > 0)
    {
      mvol += cvol[i];
      ++nmarked;
    }
  }
  res.volume = allreduce_sum(comm, vol);
  res.marked_volume = allreduce_sum(comm, mvol);
  res.cells_marked = allreduce_sum(comm, nmarked);
  auto local_max = [](const std::vector<double>& v)
  { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
  res.peak_hoffman = allreduce_max(comm, local_max(hi));
  res.peak_von_mises = allreduce_max(comm, local_max(vmi));
  res.peak_chang_springer = allreduce_max(comm, local_max(csi));
  return {std::move(marker), std::move(seed)};
}

} // namespace

ScreenResult run_screen(MPI_Comm comm, const Case& c, const RunOptions& opt)
{
  const auto t_start = std::chrono::steady_clock::now();
  int rank = 0, nranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &nranks);
  const bool talk = opt.verbose && rank == 0;
  const bool beam = c.structure == Structure::beam;
  const int nv = beam ? 3 : 6; // Voigt size
  const int gdim = beam ? 2 : 3;
  const auto& st = c.screen;

  // Mesh, spaces, functions
  LaminateMesh lm = build_mesh(comm, c);
  auto mesh = lm.mesh;
  const int tdim = mesh->topology().dim(), fdim = tdim - 1;
  const dm::CellType cell_type = mesh->topology().cell_type();
  const FormSet fs = forms_for(st.cell);
  auto V = std::make_shared<FunctionSpace>(fem::create_functionspace(fs.residual_space, "v", mesh));
  auto Sq =
      std::make_shared<FunctionSpace>(fem::create_functionspace(fs.residual_space, "sigma", mesh));
  auto Tq = std::make_shared<FunctionSpace>(
      fem::create_functionspace(fs.jacobian_space, "tangent", mesh));
  auto Td = std::make_shared<FunctionSpace>(
      fem::create_functionspace(fs.residual_space, "traction", mesh));
  auto u = std::make_shared<Function>(V);
  auto sigma = std::make_shared<Function>(Sq);
  auto tangent = std::make_shared<Function>(Tq);
  auto traction = std::make_shared<Function>(Td);
  u->name = "displacement";

  const std::int32_t ncells = mesh->topology().index_map(tdim)->size_local();
  const auto& qdofmap = *Sq->dofmap();
  const std::size_t nq = qdofmap.cell_dofs(0).size();
  if (qdofmap.bs() != nv || Tq->dofmap()->bs() != nv * nv)
    throw std::runtime_error(
        fmt::format("fdem-screen: quadrature spaces of block size {} and {}, expected {} and {}",
                    qdofmap.bs(), Tq->dofmap()->bs(), nv, nv * nv));

  // Laws per ply, committed and trial states per point.
  std::vector<PointLaw> laws;
  for (const auto& p : c.plies)
  {
    const auto& m = c.materials.at(p.material);
    const PlasticityOf* pl = c.plasticity_of(p.material);
    PointLaw law = make_law(m, p.angle, pl ? pl->yield : 0.0, pl ? pl->hardening : 0.0, nv);
    law.plastic = st.plasticity;
    laws.push_back(law);
  }
  const std::size_t npts = static_cast<std::size_t>(ncells) * nq;
  std::vector<PointState> state(npts), trial(npts);
  std::vector<double> stress(npts * static_cast<std::size_t>(nv), 0.0);

  // Cell geometry: centroids, volumes, z range.
  const auto& xdofmap = mesh->geometry().dofmap();
  std::span<const double> xg = mesh->geometry().x();
  const int zax = lm.normal_axis;
  std::vector<double> cvol(static_cast<std::size_t>(ncells)), zlo(static_cast<std::size_t>(ncells)),
      zhi(static_cast<std::size_t>(ncells));
  std::vector<std::array<double, 3>> cmid(static_cast<std::size_t>(ncells));
  for (std::int32_t ci = 0; ci < ncells; ++ci)
  {
    const auto nodes = xdofmap.links(ci);
    const auto i = static_cast<std::size_t>(ci);
    cvol[i] =
        cell_measure(xg, nodes, cell_type) * (beam ? c.width : 1.0); // a beam's cells: area x width
    std::array<double, 3> m{0, 0, 0};
    zlo[i] = 1e300;
    zhi[i] = -1e300;
    for (auto n : nodes)
    {
      for (int d = 0; d < 3; ++d)
        m[static_cast<std::size_t>(d)] +=
            xg[3 * static_cast<std::size_t>(n) + static_cast<std::size_t>(d)];
      const double z = xg[3 * static_cast<std::size_t>(n) + static_cast<std::size_t>(zax)];
      zlo[i] = std::min(zlo[i], z);
      zhi[i] = std::max(zhi[i], z);
    }
    for (auto& v : m)
      v /= static_cast<double>(nodes.size());
    cmid[i] = m;
  }
  const double tol = 1e-6 * std::max({c.length, c.width, c.thickness});

  // Supports: one homogeneous condition per face and component.
  mesh->topology_mutable().create_connectivity(fdim, tdim);
  std::vector<std::shared_ptr<const fem::DirichletBC<double>>> bcs;
  for (const auto& sp : c.supports)
  {
    const auto [axis, value] = face_plane(c, sp.face);
    const auto facets = face_facets(*mesh, axis, value, tol);
    for (int comp = 0; comp < 3; ++comp)
    {
      if (!sp.fixed[static_cast<std::size_t>(comp)])
        continue;
      const int mc = beam && comp == 2 ? 1 : comp;
      auto Vc = V->sub({mc});
      auto dofs = fem::locate_dofs_topological(*Vc, fdim, facets);
      bcs.push_back(std::make_shared<fem::DirichletBC<double>>(0.0, std::move(dofs), Vc));
    }
  }

  LoadField loads = build_loads(comm, c, lm, cmid, tol);
  const auto& load_facets = loads.facets;
  const auto& cell_traction = loads.traction;
  const auto& cell_facet = loads.cell_facet;
  const std::array<double, 3> applied = loads.applied;
  auto facet_tags = std::make_shared<dm::MeshTags<std::int32_t>>(
      mesh, fdim, std::vector<std::int32_t>(load_facets),
      std::vector<std::int32_t>(load_facets.size(), 1));
  // The traction field for a factor per load.
  auto set_traction = [&](const std::vector<double>& factor)
  {
    auto x = traction->x()->mutable_array();
    std::fill(x.begin(), x.end(), 0.0);
    const auto& dm_t = *Td->dofmap();
    for (std::int32_t ci = 0; ci < ncells; ++ci)
    {
      if (cell_facet[static_cast<std::size_t>(ci)] < 0)
        continue;
      double t[3] = {0, 0, 0};
      for (std::size_t li = 0; li < c.loads.size(); ++li)
        for (int d = 0; d < 3; ++d)
          t[d] += factor[li] *
                  cell_traction[li][static_cast<std::size_t>(ci)][static_cast<std::size_t>(d)];
      const auto dof =
          static_cast<std::size_t>(dm_t.cell_dofs(ci)[0]) * static_cast<std::size_t>(gdim);
      x[dof] = t[0];
      x[dof + 1] = beam ? t[2] : t[1];
      if (!beam)
        x[dof + 2] = t[2];
    }
  };
  // The envelope: each load at its history's largest |factor|.
  std::vector<double> peak_factor(c.loads.size());
  for (std::size_t li = 0; li < c.loads.size(); ++li)
  {
    const auto& f = c.loads[li].history.values();
    peak_factor[li] = f.empty() ? 1.0 : 0.0;
    for (double v : f)
      peak_factor[li] = std::max(peak_factor[li], std::abs(v));
  }
  auto scaled = [&](double k)
  {
    std::vector<double> f(peak_factor);
    for (auto& v : f)
      v *= k;
    return f;
  };

  // Forms and the strain expression.
  const std::map<dolfinx::fem::IntegralType, const dm::MeshTags<int>*> subdomains = {
      {fem::IntegralType::exterior_facet, facet_tags.get()}};
  auto Fform = std::make_shared<fem::Form<double>>(fem::create_form<double>(
      *fs.residual, {V}, {{"sigma", sigma}, {"traction", traction}}, {}, subdomains));
  auto Jform = std::make_shared<fem::Form<double>>(
      fem::create_form<double>(*fs.jacobian, {V, V}, {{"tangent", tangent}}, {}, {}));
  auto Wform = std::make_shared<fem::Form<double>>(fem::create_form<double>(
      *fs.work, {}, {{"traction", traction}, {"u", u}}, {}, subdomains, mesh));
  const auto strain_expr = fem::create_expression<double>(*fs.strain, {{"u", u}}, {}, mesh);
  std::vector<std::int32_t> all_cells(static_cast<std::size_t>(ncells));
  std::iota(all_cells.begin(), all_cells.end(), 0);
  xt::xtensor<double, 2> strain(
      {static_cast<std::size_t>(ncells), nq * static_cast<std::size_t>(nv)});

  // Constitutive update at every point from the committed state.
  int failed_points = 0, plastic_points = 0;
  auto update_points = [&]()
  {
    strain_expr.eval(std::span<const std::int32_t>(all_cells), strain);
    auto sx = sigma->x()->mutable_array();
    auto tx = tangent->x()->mutable_array();
    failed_points = 0;
    plastic_points = 0;
    const auto& tdm = *Tq->dofmap();
    const std::size_t nvs = static_cast<std::size_t>(nv);
    for (std::int32_t ci = 0; ci < ncells; ++ci)
    {
      const auto i = static_cast<std::size_t>(ci);
      const PointLaw& law = laws[static_cast<std::size_t>(lm.ply_of_cell[i])];
      const auto sd = qdofmap.cell_dofs(ci);
      const auto td = tdm.cell_dofs(ci);
      for (std::size_t q = 0; q < nq; ++q)
      {
        const std::size_t k = i * nq + q;
        double* s = &stress[k * nvs];
        double tan[36];
        const PointResult r = return_map(law, &strain(i, q * nvs), state[k], trial[k], s, tan);
        if (!r.converged)
          ++failed_points;
        if (r.plastic)
          ++plastic_points;
        std::copy_n(s, nvs, &sx[static_cast<std::size_t>(sd[q]) * nvs]);
        std::copy_n(tan, nvs * nvs, &tx[static_cast<std::size_t>(td[q]) * nvs * nvs]);
      }
    }
  };

  // Linear algebra
  dolfinx::la::petsc::Matrix A(fem::petsc::create_matrix(*Jform), false);
  MatSetOption(A.mat(), MAT_SYMMETRIC, PETSC_TRUE);
  MatSetOption(A.mat(), MAT_SYMMETRY_ETERNAL, PETSC_TRUE);
  const auto imap = V->dofmap()->index_map;
  const int bs = V->dofmap()->index_map_bs();
  dolfinx::la::Vector<double> b(imap, bs), du(imap, bs);
  Vec b_p = dolfinx::la::petsc::create_vector_wrap(b);
  Vec du_p = dolfinx::la::petsc::create_vector_wrap(du);
  dolfinx::la::petsc::KrylovSolver ksp(comm);
  // Defaults by [screen] linear_solver; any -screen_* PETSc option given on
  // the command line or in PETSC_OPTIONS wins.
  auto fallback = [](const char* name, const char* value)
  {
    PetscBool set = PETSC_FALSE;
    PetscOptionsHasName(nullptr, nullptr, name, &set);
    if (!set)
      PetscOptionsSetValue(nullptr, name, value);
  };
  if (st.linear_solver == "direct")
  {
    fallback("-screen_ksp_type", "preonly");
    fallback("-screen_pc_type",
             "cholesky"); // the consistent tangent of associative plasticity is symmetric
    // CHOLMOD (supernodal, serial) is about 20% faster than MUMPS with
    // Debian's PORD ordering on one rank; MUMPS on several.
    fallback("-screen_pc_factor_mat_solver_type", nranks == 1 ? "cholmod" : "mumps");
  }
  else
  {
    fallback("-screen_ksp_type", "cg");
    fallback("-screen_pc_type", "gamg");
    fallback("-screen_ksp_rtol", "1e-10");
  }
  // The rigid body modes as the near null space of the iterative solver's
  // algebraic multigrid (translations and rotations at the dof
  // coordinates), owned PETSc vectors (not wraps: GAMG keeps them).
  MatNullSpace near_null = nullptr;
  if (st.linear_solver == "iterative")
  {
    const std::vector<double> xd = V->tabulate_dof_coordinates(false);
    const std::int32_t nown = imap->size_local();
    const int nmodes = beam ? 3 : 6;
    std::vector<Vec> modes(static_cast<std::size_t>(nmodes));
    for (int k = 0; k < nmodes; ++k)
    {
      dolfinx::la::Vector<double> m(imap, bs);
      auto a = m.mutable_array();
      for (std::int32_t i = 0; i < nown; ++i)
      {
        const double* X = &xd[3 * static_cast<std::size_t>(i)];
        double* v = &a[static_cast<std::size_t>(i * bs)];
        if (beam)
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
    MatNullSpaceCreate(comm, PETSC_FALSE, nmodes, modes.data(), &near_null);
    MatSetNearNullSpace(A.mat(), near_null);
    for (auto& v : modes)
      VecDestroy(&v);
  }
  ksp.set_options_prefix("screen_");
  ksp.set_from_options();

  double t_points = 0, t_residual = 0, t_jacobian = 0, t_solve = 0;
  bool elastic_factorised = false;
  int factorisations = 0;
  auto clock = [] { return std::chrono::steady_clock::now(); };
  auto secs = [](auto from, auto to) { return std::chrono::duration<double>(to - from).count(); };
  auto assemble_residual = [&]()
  {
    auto ba = b.mutable_array();
    std::fill(ba.begin(), ba.end(), 0.0);
    fem::assemble_vector(ba, *Fform);
    b.scatter_rev(std::plus<double>());
    fem::set_bc(ba, bcs);
  };
  auto assemble_jacobian = [&]()
  {
    MatZeroEntries(A.mat());
    fem::assemble_matrix(dolfinx::la::petsc::Matrix::set_block_fn(A.mat(), ADD_VALUES), *Jform,
                         bcs);
    MatAssemblyBegin(A.mat(), MAT_FLUSH_ASSEMBLY);
    MatAssemblyEnd(A.mat(), MAT_FLUSH_ASSEMBLY);
    fem::set_diagonal<double>(dolfinx::la::petsc::Matrix::set_fn(A.mat(), INSERT_VALUES), *V, bcs);
    MatAssemblyBegin(A.mat(), MAT_FINAL_ASSEMBLY);
    MatAssemblyEnd(A.mat(), MAT_FINAL_ASSEMBLY);
  };

  // The reference force: |F_ext| at the envelope.
  set_traction(scaled(1.0));
  {
    auto sx = sigma->x()->mutable_array();
    std::fill(sx.begin(), sx.end(), 0.0);
  }
  assemble_residual();
  const double fref = dolfinx::la::norm(b);
  if (!std::isfinite(fref))
    throw InputError(fmt::format("{}: the loads' force on the mesh is not finite (|F| = {:g}): a "
                                 "force or a length is out of range",
                                 c.file.string(), fref));
  if (!(fref > 0))
    throw InputError(
        fmt::format("{}: the loads give no force on the free degrees of freedom (every loaded "
                    "node is held by a support)",
                    c.file.string()));

  // Probes: the nearest dof of V (owned), its owner rank.
  const std::vector<double> dofx =
      opt.probes.empty() ? std::vector<double>() : V->tabulate_dof_coordinates(false);
  const std::int32_t nowned = imap->size_local();
  struct ProbeAt
  {
    int owner;
    std::int32_t block;
  };
  std::vector<ProbeAt> probes;
  for (const auto& p : opt.probes)
  {
    const double q[3] = {p[0], beam ? p[2] : p[1], beam ? 0.0 : p[2]};
    struct
    {
      double d;
      int r;
    } best{1e300, rank}, gbest{};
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
    MPI_Allreduce(&best, &gbest, 1, MPI_DOUBLE_INT, MPI_MINLOC, comm);
    probes.push_back({gbest.r, gbest.r == rank ? blk : -1});
  }
  auto probe_values = [&]()
  {
    std::vector<std::array<double, 3>> out;
    const auto ux = u->x()->array();
    for (const auto& pr : probes)
    {
      double v[3] = {0, 0, 0};
      if (pr.owner == rank)
      {
        const auto k = static_cast<std::size_t>(pr.block) * static_cast<std::size_t>(gdim);
        v[0] = ux[k];
        if (beam)
          v[2] = ux[k + 1];
        else
        {
          v[1] = ux[k + 1];
          v[2] = ux[k + 2];
        }
      }
      MPI_Bcast(v, 3, MPI_DOUBLE, pr.owner, comm);
      out.push_back({v[0], v[1], v[2]});
    }
    return out;
  };

  ScreenResult res;
  res.ranks = nranks;
  res.applied_force = applied;
  res.dofs = static_cast<std::int64_t>(imap->size_global()) * bs;
  res.cells = static_cast<std::int64_t>(mesh->topology().index_map(tdim)->size_global());
  if (talk)
    fmt::print("fdem-screen: {} cells, {} unknowns, {} rank(s), {} load step(s)\n", res.cells,
               res.dofs, nranks, st.steps);

  // Output: a temporary folder renamed into place when complete.
  std::unique_ptr<dolfinx::io::XDMFFile> xdmf;
  const std::filesystem::path tmp_dir = opt.out_dir / ".screen.part";
  std::shared_ptr<FunctionSpace> V1;
  std::shared_ptr<Function> u1;
  if (!opt.out_dir.empty())
  {
    if (rank == 0)
    {
      std::filesystem::create_directories(opt.out_dir);
      std::filesystem::remove_all(tmp_dir);
      std::filesystem::create_directories(tmp_dir);
    }
    MPI_Barrier(comm);
    xdmf = std::make_unique<dolfinx::io::XDMFFile>(comm, tmp_dir / "screen.xdmf", "w");
    xdmf->write_mesh(*mesh);
    V1 = p1_space(mesh, gdim);
    u1 = std::make_shared<Function>(V1);
    u1->name = "displacement";
  }

  // The indices of every cell, the largest over its points, and their
  // envelope over the steps (what the marking uses).
  const std::size_t nc = static_cast<std::size_t>(ncells);
  std::vector<double> hi(nc, 0), vmi(nc, 0), csi(nc, 0), kap(nc, 0);
  auto envelope_indices = [&](StepRecord& rec)
  {
    double pk = 0, pcs = 0, pvol = 0;
    for (std::size_t i = 0; i < nc; ++i)
    {
      const PointLaw& law = laws[static_cast<std::size_t>(lm.ply_of_cell[i])];
      double h = 0, cs = 0;
      for (std::size_t q = 0; q < nq; ++q)
      {
        const double* sg = &stress[(i * nq + q) * static_cast<std::size_t>(nv)];
        h = std::max(h, failure_index(law, sg));
        vmi[i] = std::max(vmi[i], von_mises(nv, sg) / law.f_ref);
        if (c.interface.normal > 0)
          cs = std::max(cs, chang_springer_index(nv, sg, c.interface.normal, c.interface.shear));
        kap[i] = std::max(kap[i], state[i * nq + q].kappa);
      }
      hi[i] = std::max(hi[i], h);
      csi[i] = std::max(csi[i], cs);
      pk = std::max(pk, h);
      pcs = std::max(pcs, cs);
      if (kap[i] > 0)
        pvol += cvol[i];
    }
    rec.peak_ply_index = allreduce_max(comm, pk);
    rec.peak_interlaminar = allreduce_max(comm, pcs);
    rec.plastic_volume = allreduce_sum(comm, pvol);
  };

  // Newmark (average acceleration, beta = 1/4, gamma = 1/2: unconditionally
  // stable, no numerical damping): the mass matrix, consistent; the
  // state u_n, v_n, a_n; R = F_int(u) - F_ext(t) + M a(u) with
  // a(u) = c0 (u - u_n) - c1 v_n - c2 a_n, and the tangent K_t + c0 M.
  const bool dynamic = st.mode == "newmark";
  const double beta = 0.25, gamma = 0.5, dt = st.time_step;
  const double c0 = dynamic ? 1.0 / (beta * dt * dt) : 0.0, c1 = dynamic ? 1.0 / (beta * dt) : 0.0,
               c2 = 1.0 / (2 * beta) - 1.0;
  std::shared_ptr<fem::Form<double>> Mform;
  std::unique_ptr<dolfinx::la::petsc::Matrix> M;
  dolfinx::la::Vector<double> un(imap, bs), vn(imap, bs), an(imap, bs), acc(imap, bs),
      Macc(imap, bs);
  Vec acc_p = dolfinx::la::petsc::create_vector_wrap(acc),
      Macc_p = dolfinx::la::petsc::create_vector_wrap(Macc);
  if (dynamic)
  {
    auto Dq =
        std::make_shared<FunctionSpace>(fem::create_functionspace(fs.mass_space, "density", mesh));
    auto rho = std::make_shared<Function>(Dq);
    auto rx = rho->x()->mutable_array();
    for (std::int32_t ci = 0; ci < ncells; ++ci)
      rx[static_cast<std::size_t>(Dq->dofmap()->cell_dofs(ci)[0])] =
          c.materials
              .at(c.plies[static_cast<std::size_t>(lm.ply_of_cell[static_cast<std::size_t>(ci)])]
                      .material)
              .rho;
    rho->x()->scatter_fwd();
    Mform = std::make_shared<fem::Form<double>>(
        fem::create_form<double>(*fs.mass, {V, V}, {{"density", rho}}, {}, {}));
    M = std::make_unique<dolfinx::la::petsc::Matrix>(fem::petsc::create_matrix(*Mform), false);
    MatZeroEntries(M->mat());
    fem::assemble_matrix(dolfinx::la::petsc::Matrix::set_block_fn(M->mat(), ADD_VALUES), *Mform,
                         bcs);
    MatAssemblyBegin(M->mat(), MAT_FLUSH_ASSEMBLY);
    MatAssemblyEnd(M->mat(), MAT_FLUSH_ASSEMBLY);
    fem::set_diagonal<double>(dolfinx::la::petsc::Matrix::set_fn(M->mat(), INSERT_VALUES), *V, bcs);
    MatAssemblyBegin(M->mat(), MAT_FINAL_ASSEMBLY);
    MatAssemblyEnd(M->mat(), MAT_FINAL_ASSEMBLY);
  }
  const std::size_t nlocal = static_cast<std::size_t>(imap->size_local() * bs);
  auto inertia_residual = [&]()
  {
    // acc = a(u); b += M acc (owned rows), then the supports' rows zero.
    const auto ux = u->x()->array();
    auto ac = acc.mutable_array();
    const auto uo = un.array(), vo = vn.array(), ao = an.array();
    for (std::size_t k = 0; k < ac.size(); ++k)
      ac[k] = c0 * (ux[k] - uo[k]) - c1 * vo[k] - c2 * ao[k];
    MatMult(M->mat(), acc_p, Macc_p);
    auto ba = b.mutable_array();
    const auto ma = Macc.array();
    for (std::size_t k = 0; k < nlocal; ++k)
      ba[k] += ma[k];
    fem::set_bc(ba, bcs);
  };

  // One Newton solve of the current step (traction set); throws when it
  // does not converge.
  auto newton = [&](StepRecord& rec, const std::string& where)
  {
    bool converged = false;
    double rnorm = 0;
    for (int it = 0; it <= st.max_iterations; ++it)
    {
      auto t0 = clock();
      update_points();
      auto t1 = clock();
      t_points += secs(t0, t1);
      const int bad = static_cast<int>(allreduce_sum(comm, static_cast<double>(failed_points)));
      t0 = clock();
      assemble_residual();
      if (dynamic)
        inertia_residual();
      rnorm = dolfinx::la::norm(b) / fref;
      t_residual += secs(t0, clock());
      if (!std::isfinite(rnorm))
        throw std::runtime_error(
            fmt::format("{}: the Newton iteration diverged at {} (iteration {}): non-finite "
                        "residual",
                        c.file.string(), where, it));
      if (rnorm <= st.tolerance && bad == 0)
      {
        converged = true;
        rec.iterations = it;
        break;
      }
      if (it == st.max_iterations)
        break;
      // The tangent is reassembled and refactorised unless it is the
      // elastic one already factorised (no point plastic, now or then).
      const bool elastic = allreduce_sum(comm, static_cast<double>(plastic_points)) == 0;
      t0 = clock();
      if (!(elastic && elastic_factorised))
      {
        assemble_jacobian();
        if (dynamic)
          MatAXPY(A.mat(), c0, M->mat(), SUBSET_NONZERO_PATTERN);
        ksp.set_operator(A.mat());
        elastic_factorised = elastic;
        ++factorisations;
      }
      t1 = clock();
      t_jacobian += secs(t0, t1);
      try
      {
        ksp.solve(du_p, b_p);
      }
      catch (const std::runtime_error& e)
      {
        throw InputError(
            fmt::format("{}: the tangent is singular at {} ({}): the [[supports]] likely leave a "
                        "rigid-body motion free (every direction and rotation must be held)",
                        c.file.string(), where, e.what()));
      }
      {
        KSPConvergedReason reason;
        KSPGetConvergedReason(ksp.ksp(), &reason);
        if (reason < 0)
          throw std::runtime_error(
              fmt::format("{}: the linear solver failed at {} (PETSc reason {})", c.file.string(),
                          where, static_cast<int>(reason)));
      }
      t_solve += secs(t1, clock());
      du.scatter_fwd();
      auto ux = u->x()->mutable_array();
      const auto da = du.array();
      for (std::size_t k = 0; k < ux.size(); ++k)
        ux[k] -= da[k];
    }
    rec.residual = rnorm;
    if (!converged)
      throw std::runtime_error(
          fmt::format("{}: Newton did not converge at {}: residual {:.3g} after {} iterations "
                      "(tolerance {:.3g}); the load may exceed the laminate's limit load "
                      "(perfect plasticity), or use more [screen] steps (a smaller time_step)",
                      c.file.string(), where, rnorm, st.max_iterations, st.tolerance));
    state = trial;
  };
  auto finish_step = [&](StepRecord& rec, int step, double out_time)
  {
    rec.probe_u = probe_values();
    // (2D forms are per unit thickness: a beam's section has width W.)
    rec.external_work = allreduce_sum(comm, fem::assemble_scalar(*Wform)) * (beam ? c.width : 1.0);
    envelope_indices(rec);
    if (talk)
      fmt::print("  step {:4d}  {} {:.4g}  Newton {:2d}  |R|/|F| {:.2e}  peak index {:.4f}  "
                 "interlaminar {:.4f}\n",
                 step, dynamic ? "t" : "factor", dynamic ? rec.time : rec.factor, rec.iterations,
                 rec.residual, rec.peak_ply_index, rec.peak_interlaminar);
    res.steps.push_back(rec);
    if (xdmf)
    {
      u1->interpolate(*u);
      xdmf->write_function(*u1, out_time);
    }
  };

  if (!dynamic)
  {
    for (int step = 1; step <= st.steps; ++step)
    {
      const double factor = static_cast<double>(step) / st.steps;
      set_traction(scaled(factor));
      StepRecord rec;
      rec.factor = factor;
      newton(rec, fmt::format("load factor {:.4g} (step {} of {})", factor, step, st.steps));
      finish_step(rec, step, factor);
    }
  }
  else
  {
    auto history_factors = [&](double t)
    {
      std::vector<double> f(c.loads.size());
      for (std::size_t li = 0; li < c.loads.size(); ++li)
        f[li] = c.loads[li].history(t);
      return f;
    };
    // At rest at t = 0, a_0 = M^-1 (F_ext(0) - F_int(0)): nonzero for a
    // load applied suddenly.
    set_traction(history_factors(0.0));
    {
      update_points();
      assemble_residual(); // F_int(0) - F_ext(0) = -F_ext(0)
      dolfinx::la::petsc::KrylovSolver mksp(comm);
      mksp.set_options_prefix("screen_mass_");
      PetscOptionsSetValue(nullptr, "-screen_mass_ksp_type", "preonly");
      PetscOptionsSetValue(nullptr, "-screen_mass_pc_type", "cholesky");
      PetscOptionsSetValue(nullptr, "-screen_mass_pc_factor_mat_solver_type", "mumps");
      mksp.set_from_options();
      mksp.set_operator(M->mat());
      Vec an_p = dolfinx::la::petsc::create_vector_wrap(an);
      mksp.solve(an_p, b_p);
      VecScale(an_p, -1.0);
      VecDestroy(&an_p);
      an.scatter_fwd();
    }
    const auto nsteps = static_cast<int>(std::ceil(st.end_time / dt - 1e-9));
    for (int step = 1; step <= nsteps; ++step)
    {
      const double t = std::min(step * dt, st.end_time + 0.5 * dt);
      const auto f = history_factors(t);
      set_traction(f);
      StepRecord rec;
      rec.time = t;
      for (double v : f)
        rec.factor = std::max(rec.factor, std::abs(v));
      // Start from u_n (the predictor a = -c1 v_n - c2 a_n).
      std::copy(un.array().begin(), un.array().end(), u->x()->mutable_array().begin());
      newton(rec, fmt::format("t = {:.4g} s (step {} of {})", t, step, nsteps));
      // a_{n+1}, v_{n+1}, u_n = u.
      {
        const auto ux = u->x()->array();
        auto uo = un.mutable_array();
        auto vo = vn.mutable_array();
        auto ao = an.mutable_array();
        for (std::size_t k = 0; k < uo.size(); ++k)
        {
          const double a1 = c0 * (ux[k] - uo[k]) - c1 * vo[k] - c2 * ao[k];
          vo[k] += dt * ((1 - gamma) * ao[k] + gamma * a1);
          ao[k] = a1;
          uo[k] = ux[k];
        }
      }
      // Kinetic energy 1/2 v.M.v
      {
        auto ac = acc.mutable_array();
        std::copy(vn.array().begin(), vn.array().end(), ac.begin());
        MatMult(M->mat(), acc_p, Macc_p);
        rec.kinetic_energy = 0.5 * dolfinx::la::inner_product(vn, Macc) * (beam ? c.width : 1.0);
      }
      finish_step(rec, step, t);
    }
  }
  VecDestroy(&acc_p);
  VecDestroy(&Macc_p);
  VecDestroy(&b_p);
  VecDestroy(&du_p);
  if (near_null)
    MatNullSpaceDestroy(&near_null);
  if (talk)
    fmt::print("  time: points {:.2f} s, residuals {:.2f} s, tangents {:.2f} s, linear solves "
               "{:.2f} s ({} "
               "factorisation(s))\n",
               t_points, t_residual, t_jacobian, t_solve, factorisations);

  const auto [marker, seed] =
      mark_region(comm, c, lm, cmid, cvol, zlo, zhi, hi, vmi, csi, tol, res);
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  res.summary = summary_text(c, res);

  if (xdmf)
  {
    // The cell fields at the last output time (the envelope's factor 1, or
    // the dynamic run's end).
    const double field_time = dynamic ? res.steps.back().time : 1.0;
    auto D0 = dg_space(mesh, 1);
    const auto& ddm = *D0->dofmap();
    auto write_cells = [&](const std::string& name, const std::vector<double>& v)
    {
      Function f(D0);
      f.name = name;
      auto x = f.x()->mutable_array();
      for (std::int32_t ci = 0; ci < ncells; ++ci)
        x[static_cast<std::size_t>(ddm.cell_dofs(ci)[0])] = v[static_cast<std::size_t>(ci)];
      f.x()->scatter_fwd();
      xdmf->write_function(f, field_time);
    };
    std::vector<double> plyv(nc);
    for (std::size_t i = 0; i < nc; ++i)
      plyv[i] = lm.ply_of_cell[i];
    write_cells("ply", plyv);
    write_cells("hoffman_index", hi);
    write_cells("von_mises_index", vmi);
    write_cells("interlaminar_index", csi);
    write_cells("plastic_strain", kap);
    write_cells("seed", seed);
    write_cells("marker", marker);
    // The region as cell tags (dolfinx MeshTags, a grid of its own): the
    // marked cells, tagged with their ply number from 1. Only when some
    // cell is marked: HDF5's collective write of an empty set fails.
    if (res.cells_marked > 0)
    {
      std::vector<std::int32_t> cells, values;
      for (std::int32_t ci = 0; ci < ncells; ++ci)
        if (marker[static_cast<std::size_t>(ci)] > 0)
        {
          cells.push_back(ci);
          values.push_back(lm.ply_of_cell[static_cast<std::size_t>(ci)] + 1);
        }
      dm::MeshTags<std::int32_t> tags(mesh, tdim, std::move(cells), std::move(values));
      tags.name = "region";
      xdmf->write_meshtags(tags, "/Xdmf/Domain/Grid[@Name='mesh']/Geometry");
    }
    xdmf->close();
    xdmf.reset();
    MPI_Barrier(comm);
    if (rank == 0)
    {
      write_region_files(tmp_dir, c, res, lm.cell_size);
      // h5 first, so that an xdmf never points at a missing file.
      for (const char* name :
           {"screen.h5", "screen.xdmf", "screen_history.csv", "region.json", "summary.txt"})
        std::filesystem::rename(tmp_dir / name, opt.out_dir / name);
      std::filesystem::remove_all(tmp_dir);
    }
    MPI_Barrier(comm);
  }
  if (talk)
    fmt::print("{}\n", res.summary);
  return res;
}

} // namespace fdem::screen
