// XDMF + HDF5 output (io/xdmf_writer.h): 3D meshes of one cell type and
// mixed, the wedge's node order for VTK, 3-component node vectors and
// Tensor6 cell fields, mesh versions, and the unchanged 2D layout. The XDMF
// is read as text, the HDF5 file with the HDF5 C API.

#include "io/xdmf_writer.h"
#include "mesh/mesh.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

using namespace fdem;
using mesh::CellType;
namespace fs = std::filesystem;

namespace
{

/// A fresh folder for one test, removed at the end (kept when
/// FDEM_TEST_KEEP_OUTPUT is set, to look at it in ParaView or h5py).
class TempDir
{
public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / "fdem_test_xdmf_writer" / name)
  {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir()
  {
    if (std::getenv("FDEM_TEST_KEEP_OUTPUT") == nullptr)
    {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

private:
  fs::path path_;
};

std::string read_text(const fs::path& p)
{
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Files of a folder that end in ".part".
std::vector<std::string> part_files(const fs::path& dir)
{
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".part")
      out.push_back(e.path().filename().string());
  return out;
}

// --- XDMF text -------------------------------------------------------------

/// The blocks of the frames' grids (`<Grid Name="step_...` to `</Grid>`).
std::vector<std::string> frame_grids(const std::string& xdmf)
{
  std::vector<std::string> out;
  const std::string open = "<Grid Name=\"step_";
  for (std::size_t pos = xdmf.find(open); pos != std::string::npos; pos = xdmf.find(open, pos + 1))
    out.push_back(xdmf.substr(pos, xdmf.find("</Grid>", pos) - pos));
  return out;
}

/// The opening tag `<NAME ...>` found at or after `from` in `text`.
std::string tag_after(const std::string& text, const std::string& name, std::size_t from = 0)
{
  const std::size_t pos = text.find("<" + name + " ", from);
  if (pos == std::string::npos)
    return {};
  return text.substr(pos, text.find('>', pos) - pos + 1);
}

/// The value of `key="..."` in a tag, or "<none>".
std::string attr(const std::string& tag, const std::string& key)
{
  const std::string k = " " + key + "=\"";
  const std::size_t pos = tag.find(k);
  if (pos == std::string::npos)
    return "<none>";
  const std::size_t b = pos + k.size();
  return tag.substr(b, tag.find('"', b) - b);
}

/// The DataItem of the element that starts with `opening` in a grid block:
/// its tag and its text (the HDF5 path).
std::pair<std::string, std::string> data_item(const std::string& grid, const std::string& opening)
{
  const std::size_t pos = grid.find(opening);
  if (pos == std::string::npos)
    return {};
  const std::size_t item = grid.find("<DataItem ", pos);
  const std::string tag = tag_after(grid, "DataItem", item);
  const std::size_t b = item + tag.size();
  return {tag, grid.substr(b, grid.find("</DataItem>", b) - b)};
}

// --- HDF5 ------------------------------------------------------------------

class H5File
{
public:
  explicit H5File(const fs::path& p) : id_(H5Fopen(p.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT))
  {
  }
  ~H5File()
  {
    if (id_ >= 0)
      H5Fclose(id_);
  }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  hid_t id() const { return id_; }
  bool exists(const std::string& path) const
  {
    return H5Lexists(id_, path.c_str(), H5P_DEFAULT) > 0;
  }
  /// Number of links in a group.
  hsize_t members(const std::string& group) const
  {
    H5G_info_t info{};
    if (H5Gget_info_by_name(id_, group.c_str(), &info, H5P_DEFAULT) < 0)
      return 0;
    return info.nlinks;
  }

private:
  hid_t id_;
};

template <class T> struct Dataset
{
  std::vector<hsize_t> dims;
  std::vector<T> values;
  bool file_type_ok = false; ///< stored as int32 LE / float64 LE
};

template <class T> Dataset<T> read_dataset(const H5File& f, const std::string& path)
{
  Dataset<T> out;
  const hid_t set = H5Dopen2(f.id(), path.c_str(), H5P_DEFAULT);
  if (set < 0)
    return out;
  const hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  out.dims.resize(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, out.dims.data(), nullptr);
  hsize_t n = 1;
  for (const hsize_t d : out.dims)
    n *= d;
  out.values.resize(static_cast<std::size_t>(n));
  const hid_t ftype = H5Dget_type(set);
  if constexpr (std::is_same_v<T, double>)
  {
    out.file_type_ok = H5Tequal(ftype, H5T_IEEE_F64LE) > 0;
    H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data());
  }
  else
  {
    out.file_type_ok = H5Tequal(ftype, H5T_STD_I32LE) > 0;
    H5Dread(set, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data());
  }
  H5Tclose(ftype);
  H5Sclose(space);
  H5Dclose(set);
  return out;
}

template <class T> T read_attribute(const H5File& f, const std::string& group, const char* name)
{
  T value{};
  const hid_t g = H5Gopen2(f.id(), group.c_str(), H5P_DEFAULT);
  const hid_t a = H5Aopen(g, name, H5P_DEFAULT);
  if constexpr (std::is_same_v<T, double>)
    H5Aread(a, H5T_NATIVE_DOUBLE, &value);
  else if constexpr (std::is_same_v<T, std::int64_t>)
    H5Aread(a, H5T_NATIVE_INT64, &value);
  else
    H5Aread(a, H5T_NATIVE_INT32, &value);
  H5Aclose(a);
  H5Gclose(g);
  return value;
}

// --- meshes and fields -----------------------------------------------------

/// A box of hexahedra whose cells with i < nx / 2 are cut into two wedges.
mesh::Mesh mixed_box(double lx, double ly, double lz, int nx, int ny, int nz)
{
  const mesh::Mesh hex = mesh::make_box(lx, ly, lz, nx, ny, nz, CellType::hexahedron8);
  mesh::Mesh m;
  m.gdim = 3;
  m.x = hex.x;
  for (std::int32_t c = 0; c < hex.num_cells(); ++c)
  {
    const auto h = hex.cell(c);
    double xc = 0;
    for (int k = 0; k < 8; ++k)
      xc += hex.x[3 * static_cast<std::size_t>(h[static_cast<std::size_t>(k)])] / 8;
    if (xc < 0.5 * lx)
    {
      const std::int32_t w0[6] = {h[0], h[1], h[2], h[4], h[5], h[6]};
      const std::int32_t w1[6] = {h[0], h[2], h[3], h[4], h[6], h[7]};
      m.add_cell(CellType::wedge6, w0);
      m.add_cell(CellType::wedge6, w1);
    }
    else
      m.add_cell(CellType::hexahedron8, h);
  }
  return m;
}

using Vec3 = std::array<double, 3>;

Vec3 point(const std::vector<double>& x, std::int32_t n)
{
  const auto i = 3 * static_cast<std::size_t>(n);
  return {x[i], x[i + 1], x[i + 2]};
}

double det3(const Vec3& a, const Vec3& b, const Vec3& c)
{
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

Vec3 sub(const Vec3& a, const Vec3& b)
{
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

/// Signed volume of a tetrahedron as vtkTetra orients it: positive when
/// (0, 1, 2) is counter-clockwise seen from 3.
double tet_volume(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3)
{
  return det3(sub(p1, p0), sub(p2, p0), sub(p3, p0)) / 6.0;
}

/// Signed volume of a wedge in VTK's node order, summed over the three
/// tetrahedra of vtkWedge::Triangulate ({0,2,1,3}, {1,3,5,4}, {1,2,5,3}),
/// as ParaView's Cell Size filter does.
double vtk_wedge_volume(const std::vector<double>& x, const std::int32_t* n)
{
  auto p = [&](int i) { return point(x, n[i]); };
  return tet_volume(p(0), p(2), p(1), p(3)) + tet_volume(p(1), p(3), p(5), p(4)) +
         tet_volume(p(1), p(2), p(5), p(3));
}

/// det of the Jacobian of a hexahedron in VTK's order (bottom 0-3, top 4-7,
/// parametric corners (0,0,0), (1,0,0), (1,1,0), (0,1,0), ...) at its centre.
double vtk_hex_jacobian(const std::vector<double>& x, const std::int32_t* n)
{
  auto p = [&](int i) { return point(x, n[i]); };
  const int er[4][2] = {{0, 1}, {3, 2}, {4, 5}, {7, 6}};
  const int es[4][2] = {{0, 3}, {1, 2}, {4, 7}, {5, 6}};
  const int et[4][2] = {{0, 4}, {1, 5}, {2, 6}, {3, 7}};
  Vec3 jr{}, js{}, jt{};
  for (int k = 0; k < 4; ++k)
    for (int d = 0; d < 3; ++d)
    {
      const auto ud = static_cast<std::size_t>(d);
      jr[ud] += 0.25 * (p(er[k][1])[ud] - p(er[k][0])[ud]);
      js[ud] += 0.25 * (p(es[k][1])[ud] - p(es[k][0])[ud]);
      jt[ud] += 0.25 * (p(et[k][1])[ud] - p(et[k][0])[ud]);
    }
  return det3(jr, js, jt);
}

/// Field values that tell frame, entity and component apart.
std::vector<double> node_field(int frame, std::size_t nodes)
{
  std::vector<double> v(3 * nodes);
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = 100.0 * frame + 0.5 * static_cast<double>(i);
  return v;
}

std::vector<double> cell_field(int frame, std::size_t cells)
{
  std::vector<double> t(6 * cells);
  for (std::size_t i = 0; i < t.size(); ++i)
    t[i] = -1000.0 * frame + 0.25 * static_cast<double>(i);
  return t;
}

/// Write two frames of `displacement` (3 per node) and `stress` (Tensor6
/// per cell) on mesh version k.
void write_two_frames(io::XdmfWriter& w, int k, std::size_t nodes, std::size_t cells)
{
  for (int f = 0; f < 2; ++f)
  {
    w.begin_frame(0.125 * f, 7 * f, k);
    w.node_vector("displacement", node_field(f, nodes), 3);
    w.cell_tensor6("stress", cell_field(f, cells));
    w.end_frame();
  }
}

std::string fmt_dims(std::size_t rows, std::size_t cols)
{
  return std::to_string(rows) + " " + std::to_string(cols);
}

/// Check a finalized output folder: the two files, no .part left.
void expect_final_files(const fs::path& dir)
{
  EXPECT_TRUE(fs::exists(dir / "results.xdmf"));
  EXPECT_TRUE(fs::exists(dir / "results.h5"));
  EXPECT_EQ(part_files(dir).size(), 0u);
}

/// Check the fields of the two frames written by write_two_frames, in the
/// XDMF text and in the HDF5 file.
void expect_two_frames(const std::string& xdmf, const H5File& h5, std::size_t nodes,
                       std::size_t cells)
{
  const auto grids = frame_grids(xdmf);
  ASSERT_EQ(grids.size(), 2u);
  for (int f = 0; f < 2; ++f)
  {
    const auto& g = grids[static_cast<std::size_t>(f)];
    const auto [u_tag, u_path] = data_item(g, "<Attribute Name=\"displacement\"");
    EXPECT_NE(g.find("<Attribute Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\">"),
              std::string::npos);
    EXPECT_EQ(attr(u_tag, "Dimensions"), fmt_dims(nodes, 3));
    EXPECT_EQ(u_path, "results.h5:/step/" + std::to_string(f) + "/displacement");
    const auto [s_tag, s_path] = data_item(g, "<Attribute Name=\"stress\"");
    EXPECT_NE(g.find("<Attribute Name=\"stress\" AttributeType=\"Tensor6\" Center=\"Cell\">"),
              std::string::npos);
    EXPECT_EQ(attr(s_tag, "Dimensions"), fmt_dims(cells, 6));
    EXPECT_EQ(s_path, "results.h5:/step/" + std::to_string(f) + "/stress");

    const std::string step = "/step/" + std::to_string(f);
    EXPECT_DOUBLE_EQ(read_attribute<double>(h5, step, "time"), 0.125 * f);
    EXPECT_EQ(read_attribute<std::int64_t>(h5, step, "step"), 7 * f);
    const auto u = read_dataset<double>(h5, step + "/displacement");
    EXPECT_TRUE(u.file_type_ok);
    EXPECT_EQ(u.dims, (std::vector<hsize_t>{nodes, 3}));
    EXPECT_EQ(u.values, node_field(f, nodes));
    const auto s = read_dataset<double>(h5, step + "/stress");
    EXPECT_TRUE(s.file_type_ok);
    EXPECT_EQ(s.dims, (std::vector<hsize_t>{cells, 6}));
    EXPECT_EQ(s.values, cell_field(f, cells));
  }
}

} // namespace

TEST(XdmfWriter, UniformWedgeMesh)
{
  const TempDir dir("wedge");
  const mesh::Mesh m = mesh::make_box(2.0, 1.0, 0.5, 2, 1, 1, CellType::wedge6);
  ASSERT_EQ(m.cell_type, CellType::wedge6);
  const std::size_t nn = 12, nc = 4;
  ASSERT_EQ(static_cast<std::size_t>(m.num_nodes()), nn);
  ASSERT_EQ(static_cast<std::size_t>(m.num_cells()), nc);
  const std::vector<std::int32_t> part = {0, 1, 2, 3};
  {
    io::XdmfWriter w(dir.path());
    const auto offsets = m.offsets();
    const auto types = m.types();
    const int k = w.write_mesh(m.x, 3, m.cells, offsets, types, part);
    EXPECT_EQ(k, 0);
    write_two_frames(w, k, nn, nc);
    EXPECT_TRUE(fs::exists(dir.path() / "results.h5.part"));
    EXPECT_FALSE(fs::exists(dir.path() / "results.h5"));
    EXPECT_FALSE(fs::exists(dir.path() / "results.xdmf"));
    w.finalize();
  }
  expect_final_files(dir.path());

  const std::string xdmf = read_text(dir.path() / "results.xdmf");
  const auto grids = frame_grids(xdmf);
  ASSERT_EQ(grids.size(), 2u);
  EXPECT_NE(grids[0].find("<Grid Name=\"step_0\""), std::string::npos);
  EXPECT_NE(grids[1].find("<Grid Name=\"step_7\""), std::string::npos);
  for (const auto& g : grids)
  {
    const std::string topo = tag_after(g, "Topology");
    EXPECT_EQ(attr(topo, "TopologyType"), "Wedge");
    EXPECT_EQ(attr(topo, "NumberOfElements"), "4");
    EXPECT_EQ(attr(topo, "NodesPerElement"), "6");
    const auto [t_tag, t_path] = data_item(g, "<Topology ");
    EXPECT_EQ(attr(t_tag, "Dimensions"), "4 6");
    EXPECT_EQ(attr(t_tag, "NumberType"), "Int");
    EXPECT_EQ(attr(t_tag, "Precision"), "4");
    EXPECT_EQ(t_path, "results.h5:/mesh/0/topology");
    EXPECT_EQ(attr(tag_after(g, "Geometry"), "GeometryType"), "XYZ");
    const auto [x_tag, x_path] = data_item(g, "<Geometry ");
    EXPECT_EQ(attr(x_tag, "Dimensions"), "12 3");
    EXPECT_EQ(x_path, "results.h5:/mesh/0/geometry");
    EXPECT_EQ(attr(data_item(g, "<Attribute Name=\"part\"").first, "Dimensions"), "4");
    EXPECT_EQ(g.find("cell_type"), std::string::npos); // one cell type: no cell_type
  }

  const H5File h5(dir.path() / "results.h5");
  ASSERT_GE(h5.id(), 0);
  const auto x = read_dataset<double>(h5, "/mesh/0/geometry");
  EXPECT_TRUE(x.file_type_ok);
  EXPECT_EQ(x.dims, (std::vector<hsize_t>{nn, 3}));
  EXPECT_EQ(x.values, m.x);
  const auto topo = read_dataset<std::int32_t>(h5, "/mesh/0/topology");
  EXPECT_TRUE(topo.file_type_ok);
  ASSERT_EQ(topo.dims, (std::vector<hsize_t>{nc, 6}));
  for (std::size_t c = 0; c < nc; ++c)
  {
    // gmsh (0, 1, 2, 3, 4, 5) stored as VTK's (0, 2, 1, 3, 5, 4).
    const std::int32_t* g = m.cells.data() + 6 * c;
    const std::int32_t* s = topo.values.data() + 6 * c;
    const std::array<std::int32_t, 6> want = {g[0], g[2], g[1], g[3], g[5], g[4]};
    EXPECT_EQ((std::array<std::int32_t, 6>{s[0], s[1], s[2], s[3], s[4], s[5]}), want)
        << "cell " << c;
    // The stored wedge has VTK's positive volume (each is a quarter of
    // the 2 x 1 x 0.5 box); gmsh's order would have it negative.
    EXPECT_NEAR(vtk_wedge_volume(m.x, s), 0.25, 1e-12) << "cell " << c;
    EXPECT_NEAR(vtk_wedge_volume(m.x, g), -0.25, 1e-12) << "cell " << c;
  }
  EXPECT_EQ(read_dataset<std::int32_t>(h5, "/mesh/0/part").values, part);
  EXPECT_FALSE(h5.exists("/mesh/0/cell_type"));
  EXPECT_FALSE(h5.exists("/mesh/0/offsets"));
  expect_two_frames(xdmf, h5, nn, nc);
}

TEST(XdmfWriter, MixedWedgeHexahedronMesh)
{
  const TempDir dir("mixed");
  const mesh::Mesh m = mixed_box(2.0, 1.0, 0.5, 2, 1, 1);
  ASSERT_EQ(m.cell_type, CellType::mixed);
  const std::size_t nn = 12, nc = 3;
  ASSERT_EQ(static_cast<std::size_t>(m.num_cells()), nc);
  const auto offsets = m.offsets();
  const auto types = m.types();
  ASSERT_EQ(types,
            (std::vector<CellType>{CellType::wedge6, CellType::wedge6, CellType::hexahedron8}));
  const std::vector<std::int32_t> part = {0, 0, 1};
  {
    io::XdmfWriter w(dir.path());
    const int k = w.write_mesh(m.x, 3, m.cells, offsets, types, part);
    write_two_frames(w, k, nn, nc);
    w.finalize();
  }
  expect_final_files(dir.path());

  // Flat XDMF mixed array: 2 wedges (code 8 + 6 nodes) and a hexahedron
  // (code 9 + 8 nodes).
  const std::size_t length = 2 * 7 + 9;
  const std::string xdmf = read_text(dir.path() / "results.xdmf");
  const auto grids = frame_grids(xdmf);
  ASSERT_EQ(grids.size(), 2u);
  for (const auto& g : grids)
  {
    const std::string topo = tag_after(g, "Topology");
    EXPECT_EQ(attr(topo, "TopologyType"), "Mixed");
    EXPECT_EQ(attr(topo, "NumberOfElements"), "3");
    EXPECT_EQ(attr(topo, "NodesPerElement"), "<none>");
    const auto [t_tag, t_path] = data_item(g, "<Topology ");
    EXPECT_EQ(attr(t_tag, "Dimensions"), std::to_string(length));
    EXPECT_EQ(t_path, "results.h5:/mesh/0/topology");
    EXPECT_EQ(attr(tag_after(g, "Geometry"), "GeometryType"), "XYZ");
    EXPECT_EQ(attr(data_item(g, "<Geometry ").first, "Dimensions"), "12 3");
    const auto [c_tag, c_path] = data_item(g, "<Attribute Name=\"cell_type\"");
    EXPECT_EQ(attr(c_tag, "Dimensions"), "3");
    EXPECT_EQ(attr(c_tag, "NumberType"), "Int");
    EXPECT_EQ(c_path, "results.h5:/mesh/0/cell_type");
  }

  const H5File h5(dir.path() / "results.h5");
  ASSERT_GE(h5.id(), 0);
  const auto topo = read_dataset<std::int32_t>(h5, "/mesh/0/topology");
  EXPECT_TRUE(topo.file_type_ok);
  ASSERT_EQ(topo.dims, (std::vector<hsize_t>{length}));
  std::vector<std::int32_t> want;
  for (std::size_t c = 0; c < 2; ++c)
  {
    const std::int32_t* g = m.cells.data() + offsets[c];
    want.insert(want.end(), {8, g[0], g[2], g[1], g[3], g[5], g[4]});
  }
  want.push_back(9);
  want.insert(want.end(), m.cells.begin() + offsets[2], m.cells.begin() + offsets[3]);
  EXPECT_EQ(topo.values, want);

  const auto ct = read_dataset<std::int32_t>(h5, "/mesh/0/cell_type");
  EXPECT_TRUE(ct.file_type_ok);
  EXPECT_EQ(ct.values,
            (std::vector<std::int32_t>{static_cast<std::int32_t>(CellType::wedge6),
                                       static_cast<std::int32_t>(CellType::wedge6),
                                       static_cast<std::int32_t>(CellType::hexahedron8)}));
  EXPECT_EQ(ct.values, (std::vector<std::int32_t>{2, 2, 3}));
  const auto off = read_dataset<std::int32_t>(h5, "/mesh/0/offsets");
  EXPECT_EQ(off.dims, (std::vector<hsize_t>{nc + 1}));
  EXPECT_EQ(off.values, (std::vector<std::int32_t>{0, 7, 14, 23}));

  // Volumes as VTK computes them: the two wedges a quarter of the 2 x 1 x
  // 0.5 box each, the hexahedron a half (its Jacobian is 1 x 1 x 0.5).
  const std::int32_t* t = topo.values.data();
  EXPECT_NEAR(vtk_wedge_volume(m.x, t + off.values[0] + 1), 0.25, 1e-12);
  EXPECT_NEAR(vtk_wedge_volume(m.x, t + off.values[1] + 1), 0.25, 1e-12);
  EXPECT_NEAR(vtk_hex_jacobian(m.x, t + off.values[2] + 1), 0.5, 1e-12);
  EXPECT_EQ(read_dataset<std::int32_t>(h5, "/mesh/0/part").values, part);
  expect_two_frames(xdmf, h5, nn, nc);
}

TEST(XdmfWriter, MeshVersionsOfDifferentTypes)
{
  // Frame 0 on a hexahedron mesh, frame 1 on a tetrahedron mesh, frame 2
  // back on the first: each grid names its own version.
  const TempDir dir("versions");
  const mesh::Mesh hex = mesh::make_box(1.0, 1.0, 1.0, 1, 1, 2, CellType::hexahedron8);
  const mesh::Mesh tet = mesh::make_box(1.0, 1.0, 1.0, 1, 1, 1, CellType::tetrahedron4);
  {
    io::XdmfWriter w(dir.path());
    const int k0 = w.write_mesh(hex, std::vector<std::int32_t>(2, 0));
    const int k1 = w.write_mesh(tet, std::vector<std::int32_t>(6, 1));
    EXPECT_EQ(k0, 0);
    EXPECT_EQ(k1, 1);
    const int order[3] = {k0, k1, k0};
    for (int f = 0; f < 3; ++f)
    {
      const mesh::Mesh& m = order[f] == 0 ? hex : tet;
      w.begin_frame(f, f, order[f]);
      w.node_vector("velocity", node_field(f, static_cast<std::size_t>(m.num_nodes())), 3);
      w.end_frame();
    }
    EXPECT_EQ(w.frames(), 3);
    w.finalize();
  }
  expect_final_files(dir.path());
  const auto grids = frame_grids(read_text(dir.path() / "results.xdmf"));
  ASSERT_EQ(grids.size(), 3u);
  const char* type[3] = {"Hexahedron", "Tetrahedron", "Hexahedron"};
  const char* cells[3] = {"2", "6", "2"};
  const char* dims[3] = {"2 8", "6 4", "2 8"};
  const char* nodes[3] = {"12 3", "8 3", "12 3"};
  const int version[3] = {0, 1, 0};
  for (std::size_t f = 0; f < 3; ++f)
  {
    const auto& g = grids[f];
    EXPECT_EQ(attr(tag_after(g, "Topology"), "TopologyType"), type[f]);
    EXPECT_EQ(attr(tag_after(g, "Topology"), "NumberOfElements"), cells[f]);
    const auto [t_tag, t_path] = data_item(g, "<Topology ");
    EXPECT_EQ(attr(t_tag, "Dimensions"), dims[f]);
    EXPECT_EQ(t_path, "results.h5:/mesh/" + std::to_string(version[f]) + "/topology");
    const auto [x_tag, x_path] = data_item(g, "<Geometry ");
    EXPECT_EQ(attr(x_tag, "Dimensions"), nodes[f]);
    EXPECT_EQ(attr(data_item(g, "<Attribute Name=\"velocity\"").first, "Dimensions"), nodes[f]);
  }
  const H5File h5(dir.path() / "results.h5");
  EXPECT_EQ(read_attribute<std::int32_t>(h5, "/step/1", "mesh"), 1);
  EXPECT_EQ(read_attribute<std::int32_t>(h5, "/step/2", "mesh"), 0);
  // Hexahedra and tetrahedra are stored in gmsh's order, which is VTK's.
  EXPECT_EQ(read_dataset<std::int32_t>(h5, "/mesh/0/topology").values, hex.cells);
  const auto t = read_dataset<std::int32_t>(h5, "/mesh/1/topology");
  EXPECT_EQ(t.values, tet.cells);
  double volume = 0;
  for (std::size_t c = 0; c < 6; ++c)
  {
    const std::int32_t* n = t.values.data() + 4 * c;
    const double v =
        tet_volume(point(tet.x, n[0]), point(tet.x, n[1]), point(tet.x, n[2]), point(tet.x, n[3]));
    EXPECT_GT(v, 0) << "tetrahedron " << c;
    volume += v;
  }
  EXPECT_NEAR(volume, 1.0, 1e-12);
  for (std::size_t c = 0; c < 2; ++c)
    EXPECT_NEAR(vtk_hex_jacobian(hex.x, hex.cells.data() + 8 * c), 0.5, 1e-12);
}

namespace
{

// The XDMF text the 2D writer produced before 3D meshes were added (the
// writer of commit 2361245), for the mesh and frames written below.
const char* const expected_2d_xdmf = R"(<?xml version="1.0"?>
<Xdmf Version="3.0" xmlns:xi="http://www.w3.org/2001/XInclude">
  <Domain>
    <Grid Name="fdem" GridType="Collection" CollectionType="Temporal">
      <Grid Name="step_0" GridType="Uniform">
        <Time Value="0"/>
        <Topology TopologyType="Triangle" NumberOfElements="2" NodesPerElement="3">
          <DataItem Dimensions="2 3" NumberType="Int" Precision="4" Format="HDF">results.h5:/mesh/0/topology</DataItem>
        </Topology>
        <Geometry GeometryType="XY">
          <DataItem Dimensions="4 2" NumberType="Float" Precision="8" Format="HDF">results.h5:/mesh/0/geometry</DataItem>
        </Geometry>
        <Attribute Name="part" AttributeType="Scalar" Center="Cell">
          <DataItem Dimensions="2" NumberType="Int" Precision="4" Format="HDF">results.h5:/mesh/0/part</DataItem>
        </Attribute>
        <Attribute Name="displacement" AttributeType="Vector" Center="Node">
          <DataItem Dimensions="4 3" NumberType="Float" Precision="8" Format="HDF">results.h5:/step/0/displacement</DataItem>
        </Attribute>
        <Attribute Name="stress" AttributeType="Tensor6" Center="Cell">
          <DataItem Dimensions="2 6" NumberType="Float" Precision="8" Format="HDF">results.h5:/step/0/stress</DataItem>
        </Attribute>
        <Attribute Name="softening" AttributeType="Scalar" Center="Cell">
          <DataItem Dimensions="2" NumberType="Float" Precision="8" Format="HDF">results.h5:/step/0/softening</DataItem>
        </Attribute>
      </Grid>
      <Grid Name="step_10" GridType="Uniform">
        <Time Value="0.5"/>
        <Topology TopologyType="Triangle" NumberOfElements="2" NodesPerElement="3">
          <DataItem Dimensions="2 3" NumberType="Int" Precision="4" Format="HDF">results.h5:/mesh/0/topology</DataItem>
        </Topology>
        <Geometry GeometryType="XY">
          <DataItem Dimensions="4 2" NumberType="Float" Precision="8" Format="HDF">results.h5:/mesh/0/geometry</DataItem>
        </Geometry>
        <Attribute Name="part" AttributeType="Scalar" Center="Cell">
          <DataItem Dimensions="2" NumberType="Int" Precision="4" Format="HDF">results.h5:/mesh/0/part</DataItem>
        </Attribute>
        <Attribute Name="displacement" AttributeType="Vector" Center="Node">
          <DataItem Dimensions="4 3" NumberType="Float" Precision="8" Format="HDF">results.h5:/step/1/displacement</DataItem>
        </Attribute>
        <Attribute Name="stress" AttributeType="Tensor6" Center="Cell">
          <DataItem Dimensions="2 6" NumberType="Float" Precision="8" Format="HDF">results.h5:/step/1/stress</DataItem>
        </Attribute>
        <Attribute Name="softening" AttributeType="Scalar" Center="Cell">
          <DataItem Dimensions="2" NumberType="Float" Precision="8" Format="HDF">results.h5:/step/1/softening</DataItem>
        </Attribute>
      </Grid>
    </Grid>
  </Domain>
</Xdmf>
)";

/// One square of two triangles, two frames of a 2-component displacement,
/// a 3-component plane tensor and a cell scalar; with the 2D write_mesh or
/// with the general one.
void write_2d(const fs::path& dir, bool general_api)
{
  const std::vector<double> x = {0, 0, 1, 0, 0, 1, 1, 1};
  const std::vector<std::int32_t> cells = {0, 1, 3, 0, 3, 2}, part = {0, 1};
  io::XdmfWriter w(dir);
  const std::vector<std::int32_t> offsets = {0, 3, 6};
  const std::vector<CellType> types(2, CellType::triangle3);
  const int k =
      general_api ? w.write_mesh(x, 2, cells, offsets, types, part) : w.write_mesh(x, cells, part);
  for (int f = 0; f < 2; ++f)
  {
    w.begin_frame(0.5 * f, 10 * f, k);
    std::vector<double> u(8), s(6), c(2);
    for (std::size_t i = 0; i < 8; ++i)
      u[i] = 100.0 * f + static_cast<double>(i);
    for (std::size_t i = 0; i < 6; ++i)
      s[i] = 1000.0 * f + static_cast<double>(i);
    for (std::size_t i = 0; i < 2; ++i)
      c[i] = f + 0.25 * static_cast<double>(i);
    if (general_api)
      w.node_vector("displacement", u, 2);
    else
      w.node_vector("displacement", u);
    w.cell_tensor("stress", s);
    w.cell_scalar("softening", c);
    w.end_frame();
  }
  w.finalize();
}

} // namespace

TEST(XdmfWriter, TwoDimensionalOutputUnchanged)
{
  for (const bool general : {false, true})
  {
    SCOPED_TRACE(general ? "general write_mesh" : "2D write_mesh");
    const TempDir dir(general ? "2d_general" : "2d");
    write_2d(dir.path(), general);
    expect_final_files(dir.path());
    EXPECT_EQ(read_text(dir.path() / "results.xdmf"), expected_2d_xdmf);

    const H5File h5(dir.path() / "results.h5");
    ASSERT_GE(h5.id(), 0);
    EXPECT_EQ(h5.members("/mesh/0"), 3u); // geometry, part, topology: nothing else
    const auto x = read_dataset<double>(h5, "/mesh/0/geometry");
    EXPECT_EQ(x.dims, (std::vector<hsize_t>{4, 2}));
    EXPECT_EQ(x.values, (std::vector<double>{0, 0, 1, 0, 0, 1, 1, 1}));
    const auto t = read_dataset<std::int32_t>(h5, "/mesh/0/topology");
    EXPECT_TRUE(t.file_type_ok);
    EXPECT_EQ(t.dims, (std::vector<hsize_t>{2, 3}));
    EXPECT_EQ(t.values, (std::vector<std::int32_t>{0, 1, 3, 0, 3, 2}));
    EXPECT_EQ(read_dataset<std::int32_t>(h5, "/mesh/0/part").dims, (std::vector<hsize_t>{2}));
    EXPECT_EQ(h5.members("/step/1"), 3u);
    const auto u = read_dataset<double>(h5, "/step/1/displacement");
    EXPECT_EQ(u.dims, (std::vector<hsize_t>{4, 3}));
    EXPECT_EQ(u.values, (std::vector<double>{100, 101, 0, 102, 103, 0, 104, 105, 0, 106, 107, 0}));
    const auto s = read_dataset<double>(h5, "/step/1/stress");
    EXPECT_EQ(s.dims, (std::vector<hsize_t>{2, 6}));
    EXPECT_EQ(s.values,
              (std::vector<double>{1000, 1001, 0, 1002, 0, 0, 1003, 1004, 0, 1005, 0, 0}));
    const auto c = read_dataset<double>(h5, "/step/1/softening");
    EXPECT_EQ(c.dims, (std::vector<hsize_t>{2}));
    EXPECT_EQ(c.values, (std::vector<double>{1, 1.25}));
  }
}

TEST(XdmfWriter, RejectsInconsistentInput)
{
  const TempDir dir("invalid");
  io::XdmfWriter w(dir.path());
  const mesh::Mesh m = mesh::make_box(1.0, 1.0, 1.0, 1, 1, 1, CellType::wedge6);
  const auto offsets = m.offsets();
  const auto types = m.types();
  const std::vector<std::int32_t> part(2, 0);
  // A wrong cell type for the offsets, a 3D cell in 2D, too few parts.
  const std::vector<CellType> hexes(2, CellType::hexahedron8);
  EXPECT_THROW(w.write_mesh(m.x, 3, m.cells, offsets, hexes, part), std::invalid_argument);
  EXPECT_THROW(w.write_mesh(m.x, 2, m.cells, offsets, types, part), std::invalid_argument);
  EXPECT_THROW(w.write_mesh(m.x, 3, m.cells, offsets, types, std::vector<std::int32_t>(1, 0)),
               std::invalid_argument);
  // A field before any frame, a field of the wrong size, 4 components.
  EXPECT_THROW(w.cell_tensor6("stress", std::vector<double>(12, 0.0)), std::logic_error);
  const int k = w.write_mesh(m.x, 3, m.cells, offsets, types, part);
  EXPECT_THROW(w.begin_frame(0, 0, k + 1), std::invalid_argument);
  w.begin_frame(0, 0, k);
  EXPECT_THROW(w.node_vector("u", std::vector<double>(3 * 7, 0.0), 3), std::invalid_argument);
  EXPECT_THROW(w.node_vector("u", std::vector<double>(4 * 8, 0.0), 4), std::invalid_argument);
  EXPECT_THROW(w.cell_tensor6("stress", std::vector<double>(6 * 3, 0.0)), std::invalid_argument);
  w.node_vector("u", std::vector<double>(3 * 8, 0.0), 3);
  w.cell_tensor6("stress", std::vector<double>(6 * 2, 0.0));
  w.end_frame();
  w.finalize();
  expect_final_files(dir.path());
}
