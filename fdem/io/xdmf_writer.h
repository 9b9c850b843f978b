#pragma once
/// XDMF 3 + HDF5 time series that ParaView and h5py read.
///
/// Layout of the HDF5 file (documented in docs/output.md):
///   /mesh/<k>/geometry   float64 [nodes][gdim]   (gdim 2: XY, 3: XYZ)
///   /mesh/<k>/topology   int32   [cells][npc]    one cell type (2D: triangles, [cells][3])
///                        int32   [length]        mixed: XDMF type code + nodes, per cell
///   /mesh/<k>/cell_type  int32   [cells]         mixed only: mesh::CellType of each cell
///   /mesh/<k>/offsets    int32   [cells + 1]     mixed only: cell c is topology[o[c]..o[c+1])
///   /mesh/<k>/part       int32   [cells]         section index
///   /step/<i>/<field>    float64 node fields [nodes][3], cell fields [cells][6]
/// with attributes time, step, mesh on each /step/<i>. Nodes are stored in
/// VTK's order, which is gmsh's except for wedges (see write_mesh). A new
/// mesh version k is written whenever the topology changes; each frame
/// refers to its own. The .h5 is written as results.h5.part and renamed by
/// finalize(); the .xdmf is written atomically by finalize().

#include "mesh/mesh.h"

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace fdem::io
{

class XdmfWriter
{
public:
  /// Opens DIR/STEM.h5.part.
  XdmfWriter(const std::filesystem::path& dir, const std::string& stem = "results");
  ~XdmfWriter();
  XdmfWriter(const XdmfWriter&) = delete;
  XdmfWriter& operator=(const XdmfWriter&) = delete;

  /// Write a mesh version (2D triangles, 2 coordinates per node, 3 nodes per
  /// cell); returns its index.
  int write_mesh(std::span<const double> x, std::span<const std::int32_t> cells,
                 std::span<const std::int32_t> part);
  /// Write a mesh version of any cell types (2D or 3D, one type or mixed):
  /// gdim coordinates per node, cell c has the nodes cells[offsets[c] ..
  /// offsets[c + 1]) in gmsh's order and the type types[c]. A 2D triangle
  /// mesh is stored exactly as by the overload above. Wedges are stored in
  /// VTK's order, the base triangle reversed: gmsh (0, 1, 2, 3, 4, 5) is
  /// stored as (0, 2, 1, 3, 5, 4) (ParaView's vtkWedge wants (0, 1, 2)
  /// clockwise seen from (3, 4, 5)); tetrahedra and hexahedra as they are.
  /// Returns the mesh version's index. Throws std::invalid_argument on
  /// inconsistent input.
  int write_mesh(std::span<const double> x, int gdim, std::span<const std::int32_t> cells,
                 std::span<const std::int32_t> offsets, std::span<const mesh::CellType> types,
                 std::span<const std::int32_t> part);
  /// The same for a mesh::Mesh (its coordinates, cells and cell types).
  int write_mesh(const mesh::Mesh& m, std::span<const std::int32_t> part);

  /// Start a frame at time t on mesh version `mesh`.
  void begin_frame(double t, long step, int mesh);
  /// A node vector field with 2 components per node (padded to 3).
  void node_vector(const std::string& name, std::span<const double> v2);
  /// A node vector field with `components` (2 or 3) per node; 2 are padded
  /// with a zero z component.
  void node_vector(const std::string& name, std::span<const double> v, int components);
  /// A symmetric 2D tensor per cell, components xx, yy, xy (stored as
  /// XDMF Tensor6 xx, yy, zz, xy, yz, xz with zeros out of plane).
  void cell_tensor(const std::string& name, std::span<const double> t3);
  /// A symmetric tensor per cell, components xx, yy, zz, xy, yz, xz (XDMF
  /// Tensor6), stored as it is.
  void cell_tensor6(const std::string& name, std::span<const double> t6);
  /// A scalar per cell.
  void cell_scalar(const std::string& name, std::span<const double> s);
  /// Flush the HDF5 file (the frame is then on disk).
  void end_frame();

  /// A frame of a point set (bonds), written to STEM_bonds.xdmf at
  /// finalize(): positions (`components` = 2 or 3 per point, stored as 3)
  /// and scalars per point, stored as /bonds/<i>/<name>.
  void begin_point_frame(double t, long step, std::span<const double> x, int components = 2);
  void point_scalar(const std::string& name, std::span<const double> s);

  /// Close the HDF5 file, rename it into place, write the XDMF atomically.
  void finalize();
  int frames() const { return static_cast<int>(frames_.size()); }

private:
  struct Attribute
  {
    std::string name, type, center;
    std::size_t rows = 0, cols = 0;
  };
  struct Frame
  {
    double t = 0;
    long step = 0;
    int mesh = 0;
    std::vector<Attribute> attributes;
  };
  /// What the XDMF text needs of a mesh version.
  struct MeshInfo
  {
    std::size_t nodes = 0, cells = 0;
    int gdim = 2;
    std::string topology = "Triangle"; ///< XDMF TopologyType
    int npc = 3;                       ///< nodes per cell, 0 for Mixed
    std::size_t length = 0;            ///< Mixed: entries of the flat topology array
  };
  void write_dataset(const std::string& path, const double* data, std::size_t rows,
                     std::size_t cols);
  void write_dataset(const std::string& path, const std::int32_t* data, std::size_t rows,
                     std::size_t cols);
  /// The frame being written (throws if begin_frame was not called).
  Frame& current_frame();
  /// Check that a field of `rows` entries fits the current frame's mesh.
  void check_rows(const std::string& name, std::size_t rows, bool per_node);
  std::string xdmf_text() const;

  std::filesystem::path dir_, h5_, xdmf_;
  std::string stem_;
  std::int64_t file_ = -1; // hid_t
  std::vector<MeshInfo> meshes_;
  std::vector<Frame> frames_;
  struct PointFrame
  {
    double t = 0;
    long step = 0;
    std::size_t points = 0;
    std::vector<std::string> scalars;
  };
  std::vector<PointFrame> point_frames_;
  std::string points_xdmf_text() const;
  bool finalized_ = false;
};

} // namespace fdem::io
