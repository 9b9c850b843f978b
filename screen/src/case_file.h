#pragma once
/// The laminate-level case file (docs/case-file.md): the structure, its
/// layup, supports, loads and the screening settings. Read by fdem-screen
/// and, later, by the coupling stage; it knows nothing of dolfinx.

#include "material/elastic_material.h"
#include "material/material_library.h"
#include "model/time_function.h"

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace fdem::screen
{

/// The structure's kind: a plate is a 3D solid [0, L] x [0, W] x [0, H];
/// a beam is a 2D plane-stress section [0, L] x [0, H] in the x-z plane
/// (the mesh's y is the laminate's z) of out-of-plane width W.
enum class Structure
{
  plate,
  beam
};

struct Ply
{
  std::string material;  ///< name in the material library
  double angle = 0;      ///< fibre angle from x about z, degrees
  double thickness = 0;  ///< mm
  double z0 = 0, z1 = 0; ///< bottom and top (filled by the reader)
};

/// A support on a face of the box: "x0" is x = 0, "x1" is x = L, and so on
/// ("y0"/"y1" do not exist for a beam; its "z0"/"z1" are the bottom and
/// top lines).
struct Support
{
  std::string face;
  std::string type;            ///< clamped, symmetry, simply_supported, fixed
  std::array<bool, 3> fixed{}; ///< the components held at zero (x, y, z)
};

/// A load: a total force spread uniformly over a patch of a face of the
/// box (`face`, default the top "z1"). The patch is given in the face's
/// own coordinates, the two other axes in the order x, y, z (z1: (x, y);
/// x1: (y, z); y0: (x, z)): the points within `radius` of `center` (a
/// circle), or in the rectangle center +- half_size; without either, the
/// whole face. In a beam a face is a line and the patch an interval
/// (center[0] +- radius or half_size[0]) of its one coordinate; the force
/// is spread over the width W.
struct Load
{
  std::string face = "z1";
  std::array<double, 2> center{};    ///< in the face's coordinates
  double radius = 0;                 ///< circle radius (0: use half_size)
  std::array<double, 2> half_size{}; ///< rectangle half sizes (0, 0 and radius 0: the whole face)
  std::array<double, 3> force{};     ///< total force at the history's peak, N
  model::TimeFunction history;       ///< the force's factor over time
  std::string key;                   ///< "loads[0]" (for messages, as the reader names it)

  bool whole_face() const { return radius == 0 && half_size[0] == 0; }
  /// Whether a point of the face, in the face's coordinates, is loaded.
  bool contains(double a, double b, bool beam) const;
};

/// Interlaminar strengths of eq (17), MPa.
struct InterfaceStrengths
{
  double normal = 0; ///< N
  double shear = 0;  ///< T
};

/// Plasticity of a material in the screen: Hoffman (orthotropic, the
/// material's strengths) or von Mises (isotropic, `yield`), with linear
/// hardening H (MPa per unit plastic strain along the reference direction,
/// docs/screen.md).
struct PlasticityOf
{
  std::string material;
  double yield = 0;     ///< von Mises yield stress (isotropic materials)
  double hardening = 0; ///< H, MPa
};

enum class Measure
{
  hoffman,
  chang_springer,
  von_mises
};

std::string to_string(Measure m);

struct ScreenSettings
{
  std::vector<Measure> measures{Measure::hoffman, Measure::chang_springer};
  double threshold = 1.0; ///< index at or above which a cell is critical
  double margin = 0.0;    ///< growth of the marked set, mm (in-plane)
  // mesh
  double cell_size = 2.0;   ///< in-plane cell size, mm
  int cells_per_ply = 1;    ///< cells through each ply's thickness
  std::string cell = "hex"; ///< hex | tet (3D); quad | tri (2D)
  double hole_size = 0;     ///< cell size at a hole's edge (0: a quarter of cell_size)
  // solver
  int steps = 4;           ///< load increments up to the envelope
  double tolerance = 1e-8; ///< Newton: |F| relative to the external force
  int max_iterations = 25;
  std::string mode =
      "static"; ///< static (the load envelope) | newmark (implicit dynamics over the histories)
  double time_step = 0; ///< newmark: the time step, s
  double end_time = 0;  ///< newmark: the end (default: the last time of the loads' histories)
  std::string linear_solver = "direct"; ///< direct (MUMPS) | iterative (CG + GAMG)
  bool plasticity = true;
};

struct Case
{
  std::filesystem::path file;
  std::string title;
  Structure structure = Structure::plate;
  double length = 0, width = 0, thickness = 0; ///< L, W and H = sum of plies
  /// A through-thickness circular hole of a plate (radius 0: none),
  /// centre in (x, y); it may cut the box's edges (a quarter hole at a
  /// corner of a symmetric model). Meshed by gmsh with tetrahedra.
  std::array<double, 2> hole_center{};
  double hole_radius = 0;
  std::vector<Ply> plies; ///< bottom (z = 0) to top
  std::vector<Support> supports;
  std::vector<Load> loads;
  InterfaceStrengths interface;
  std::vector<PlasticityOf> plasticity;
  material::MaterialLibrary materials; ///< those the plies use
  ScreenSettings screen;

  int dimension() const { return structure == Structure::plate ? 3 : 2; }
  /// The largest |factor| of each load's history (the envelope), times
  /// its force.
  std::array<double, 3> peak_force(const Load& l) const;
  const PlasticityOf* plasticity_of(const std::string& material) const;
};

/// The range of every length of a case (mm): the structure, plies, hole,
/// load patches and cell sizes. Beyond it volumes under- or overflow.
inline constexpr double min_length = 1e-6, max_length = 1e6;

/// The largest magnitude of a load's force component, N: about the weight of
/// 100 million tonnes; far beyond it the tractions and residuals overflow.
inline constexpr double max_force = 1e12;

/// The most Newton iterations a load step may be given.
inline constexpr long max_newton_iterations = 1000;

/// Memory of the screen per cell, bytes, measured with /usr/bin/time on the
/// bundled plate (examples/plate_impact/case.toml) at size 2 and 1 mm (5070
/// and 19635 27-node hexahedra: 355 and 388 kB a cell with the direct solver,
/// about 100 kB with the iterative one) and a beam of 8000 9-node
/// quadrilaterals (16 kB a cell). A tetrahedral box has six tetrahedra per
/// hexahedron and about as many nodes: a sixth of a hexahedron each.
inline constexpr double screen_bytes_per_hex_direct = 400e3;
inline constexpr double screen_bytes_per_hex_iterative = 120e3;
inline constexpr double screen_bytes_per_quad = 20e3;
/// dolfinx numbers the cells of a rank with 32-bit integers.
inline constexpr double max_screen_cells = 2147483647.0;

/// The screen's mesh before it is built: its number of cells (an estimate
/// for a plate with a hole, which gmsh meshes) and the memory the analysis
/// will take (from the measured bytes per cell above).
struct MeshEstimate
{
  double cells = 0;
  double bytes = 0;
  std::string shape; ///< "19 x 13 x 5 hexahedra", for messages
};
MeshEstimate estimate_mesh(const Case& c);

/// The machine's physical memory, bytes (0 if unknown).
double physical_memory();

/// Read and check a case file: every error names the file, key and value
/// (fdem::InputError). A mesh of more than max_screen_cells cells, or one
/// whose estimated memory exceeds the physical memory, is refused.
Case read_case(const std::filesystem::path& file);

} // namespace fdem::screen
