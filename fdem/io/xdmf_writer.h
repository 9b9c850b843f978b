#pragma once
/// XDMF 3 + HDF5 time series that ParaView and h5py read.
///
/// Layout of the HDF5 file (documented in docs/output.md):
///   /mesh/<k>/geometry   float64 [nodes][2]
///   /mesh/<k>/topology   int32   [cells][3]
///   /mesh/<k>/part       int32   [cells]         section index
///   /step/<i>/<field>    float64 node fields [nodes][3], cell fields [cells][6]
/// with attributes time, step, mesh on each /step/<i>. A new mesh version k
/// is written whenever the topology changes; each frame refers to its own.
/// The .h5 is written as results.h5.part and renamed by finalize(); the
/// .xdmf is written atomically by finalize().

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

  /// Write a mesh version (2D triangles); returns its index.
  int write_mesh(std::span<const double> x, std::span<const std::int32_t> cells,
                 std::span<const std::int32_t> part);

  /// Start a frame at time t on mesh version `mesh`.
  void begin_frame(double t, long step, int mesh);
  /// A node vector field with 2 components per node (padded to 3).
  void node_vector(const std::string& name, std::span<const double> v2);
  /// A symmetric 2D tensor per cell, components xx, yy, xy (stored as
  /// XDMF Tensor6 xx, yy, zz, xy, yz, xz with zeros out of plane).
  void cell_tensor(const std::string& name, std::span<const double> t3);
  /// A scalar per cell.
  void cell_scalar(const std::string& name, std::span<const double> s);
  /// Flush the HDF5 file (the frame is then on disk).
  void end_frame();

  /// A frame of a point set (bonds), written to STEM_bonds.xdmf at
  /// finalize(): positions (2 per point) and scalars per point, stored as
  /// /bonds/<i>/<name>.
  void begin_point_frame(double t, long step, std::span<const double> x2);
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
  struct MeshInfo
  {
    std::size_t nodes = 0, cells = 0;
  };
  void write_dataset(const std::string& path, const double* data, std::size_t rows,
                     std::size_t cols);
  void write_dataset(const std::string& path, const std::int32_t* data, std::size_t rows,
                     std::size_t cols);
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
