#include "io/xdmf_writer.h"

#include "io/atomic_file.h"

#include <fmt/format.h>
#include <hdf5.h>

#include <limits>
#include <stdexcept>
#include <utility>

namespace fdem::io
{

namespace
{
void check(herr_t status, const std::string& what)
{
  if (status < 0)
    throw std::runtime_error("HDF5: cannot " + what);
}

/// Create every missing group of an absolute path's parent.
void ensure_groups(hid_t file, const std::string& path)
{
  std::size_t pos = 1;
  while ((pos = path.find('/', pos)) != std::string::npos)
  {
    const std::string g = path.substr(0, pos);
    if (H5Lexists(file, g.c_str(), H5P_DEFAULT) <= 0)
    {
      hid_t id = H5Gcreate2(file, g.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (id < 0)
        throw std::runtime_error("HDF5: cannot create group " + g);
      H5Gclose(id);
    }
    ++pos;
  }
}
} // namespace

XdmfWriter::XdmfWriter(const std::filesystem::path& dir, const std::string& stem)
    : dir_(dir), h5_(dir / (stem + ".h5")), xdmf_(dir / (stem + ".xdmf")), stem_(stem)
{
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // errors are reported by exceptions
  std::filesystem::remove(h5_);
  std::filesystem::remove(xdmf_);
  std::filesystem::remove(dir / (stem + "_bonds.xdmf"));
  const auto part = part_path(h5_);
  file_ = H5Fcreate(part.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0)
    throw std::runtime_error(fmt::format("{}: cannot create HDF5 file", part.string()));
}

XdmfWriter::~XdmfWriter()
{
  if (file_ >= 0)
    H5Fclose(file_); // not finalized: only the .part file remains
}

void XdmfWriter::write_dataset(const std::string& path, const double* data, std::size_t rows,
                               std::size_t cols)
{
  ensure_groups(file_, path);
  const hsize_t dims[2] = {rows, cols};
  hid_t space = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
  hid_t set =
      H5Dcreate2(file_, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (set < 0)
    throw std::runtime_error("HDF5: cannot create dataset " + path);
  check(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + path);
  H5Dclose(set);
  H5Sclose(space);
}

void XdmfWriter::write_dataset(const std::string& path, const std::int32_t* data, std::size_t rows,
                               std::size_t cols)
{
  ensure_groups(file_, path);
  const hsize_t dims[2] = {rows, cols};
  hid_t space = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
  hid_t set =
      H5Dcreate2(file_, path.c_str(), H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (set < 0)
    throw std::runtime_error("HDF5: cannot create dataset " + path);
  check(H5Dwrite(set, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + path);
  H5Dclose(set);
  H5Sclose(space);
}

int XdmfWriter::write_mesh(std::span<const double> x, std::span<const std::int32_t> cells,
                           std::span<const std::int32_t> part)
{
  const int k = static_cast<int>(meshes_.size());
  const std::size_t nn = x.size() / 2, nc = cells.size() / 3;
  if (part.size() != nc)
    throw std::invalid_argument(
        fmt::format("write_mesh: {} part entries for {} cells", part.size(), nc));
  write_dataset(fmt::format("/mesh/{}/geometry", k), x.data(), nn, 2);
  write_dataset(fmt::format("/mesh/{}/topology", k), cells.data(), nc, 3);
  write_dataset(fmt::format("/mesh/{}/part", k), part.data(), nc, 1);
  meshes_.push_back({nn, nc, 2, "Triangle", 3, 0});
  return k;
}

int XdmfWriter::write_mesh(std::span<const double> x, int gdim, std::span<const std::int32_t> cells,
                           std::span<const std::int32_t> offsets,
                           std::span<const mesh::CellType> types,
                           std::span<const std::int32_t> part)
{
  using mesh::CellType;
  auto fail = [](const std::string& what) { throw std::invalid_argument("write_mesh: " + what); };
  if (gdim != 2 && gdim != 3)
    fail(fmt::format("geometric dimension {} (2 or 3)", gdim));
  if (x.size() % static_cast<std::size_t>(gdim) != 0)
    fail(fmt::format("{} coordinates are not {} per node", x.size(), gdim));
  const std::size_t nn = x.size() / static_cast<std::size_t>(gdim), nc = types.size();
  if (offsets.size() != nc + 1 || offsets[0] != 0 ||
      static_cast<std::size_t>(offsets[nc]) != cells.size())
    fail(fmt::format("{} offsets for {} cells of {} nodes in all", offsets.size(), nc,
                     cells.size()));
  if (part.size() != nc)
    fail(fmt::format("{} part entries for {} cells", part.size(), nc));
  bool uniform = true;
  for (std::size_t c = 0; c < nc; ++c)
  {
    const CellType t = types[c];
    if (t == CellType::mixed || nodes_per_cell(t) != offsets[c + 1] - offsets[c])
      fail(fmt::format("cell {} has {} nodes, a {} has {}", c, offsets[c + 1] - offsets[c],
                       mesh::cell_type_name(t), nodes_per_cell(t)));
    if (mesh::cell_dim(t) > gdim)
      fail(fmt::format("cell {} is a {} in {}D", c, mesh::cell_type_name(t), gdim));
    uniform = uniform && t == types[0];
  }
  for (const std::int32_t n : cells)
    if (n < 0 || static_cast<std::size_t>(n) >= nn)
      fail(fmt::format("node {} out of range (0 to {})", n, nn));
  const CellType type = nc > 0      ? types[0]
                        : gdim == 2 ? CellType::triangle3
                                    : CellType::tetrahedron4;

  if (gdim == 2 && uniform && type == CellType::triangle3)
    return write_mesh(x, cells, part); // the 2D layout, unchanged

  // XDMF's name and mixed-topology code of a cell type (XdmfTopologyType:
  // Triangle 0x4, Tetrahedron 0x6, Wedge 0x8, Hexahedron 0x9).
  auto xdmf_type = [](CellType t) -> std::pair<const char*, std::int32_t>
  {
    switch (t)
    {
    case CellType::triangle3:
      return {"Triangle", 4};
    case CellType::tetrahedron4:
      return {"Tetrahedron", 6};
    case CellType::wedge6:
      return {"Wedge", 8};
    case CellType::hexahedron8:
      return {"Hexahedron", 9};
    case CellType::mixed:
      break;
    }
    return {"Mixed", 0};
  };
  // Append the nodes of cell c in VTK's order: a gmsh wedge's base triangle
  // 0, 1, 2 is counter-clockwise seen from its top 3, 4, 5, vtkWedge's is
  // clockwise (its normal points away from the top).
  auto append_nodes = [&](std::vector<std::int32_t>& out, std::size_t c)
  {
    const std::int32_t* p = cells.data() + offsets[c];
    if (types[c] == CellType::wedge6)
      out.insert(out.end(), {p[0], p[2], p[1], p[3], p[5], p[4]});
    else
      out.insert(out.end(), p, p + (offsets[c + 1] - offsets[c]));
  };

  const int k = static_cast<int>(meshes_.size());
  write_dataset(fmt::format("/mesh/{}/geometry", k), x.data(), nn, static_cast<std::size_t>(gdim));
  MeshInfo info{nn, nc, gdim, "", 0, 0};
  std::vector<std::int32_t> topo;
  if (uniform)
  {
    info.topology = xdmf_type(type).first;
    info.npc = nodes_per_cell(type);
    topo.reserve(cells.size());
    for (std::size_t c = 0; c < nc; ++c)
      append_nodes(topo, c);
    write_dataset(fmt::format("/mesh/{}/topology", k), topo.data(), nc,
                  static_cast<std::size_t>(info.npc));
  }
  else
  {
    info.topology = "Mixed";
    info.length = cells.size() + nc;
    if (info.length > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
      fail(fmt::format("mixed topology of {} entries exceeds int32", info.length));
    topo.reserve(info.length);
    std::vector<std::int32_t> off(nc + 1, 0), ct(nc);
    for (std::size_t c = 0; c < nc; ++c)
    {
      topo.push_back(xdmf_type(types[c]).second);
      append_nodes(topo, c);
      off[c + 1] = static_cast<std::int32_t>(topo.size());
      ct[c] = static_cast<std::int32_t>(types[c]);
    }
    write_dataset(fmt::format("/mesh/{}/topology", k), topo.data(), info.length, 1);
    write_dataset(fmt::format("/mesh/{}/cell_type", k), ct.data(), nc, 1);
    write_dataset(fmt::format("/mesh/{}/offsets", k), off.data(), nc + 1, 1);
  }
  write_dataset(fmt::format("/mesh/{}/part", k), part.data(), nc, 1);
  meshes_.push_back(std::move(info));
  return k;
}

int XdmfWriter::write_mesh(const mesh::Mesh& m, std::span<const std::int32_t> part)
{
  const auto offsets = m.offsets();
  const auto types = m.types();
  return write_mesh(m.x, m.gdim, m.cells, offsets, types, part);
}

XdmfWriter::Frame& XdmfWriter::current_frame()
{
  if (frames_.empty())
    throw std::logic_error("XdmfWriter: a field written before begin_frame");
  return frames_.back();
}

void XdmfWriter::check_rows(const std::string& name, std::size_t rows, bool per_node)
{
  const auto& m = meshes_[static_cast<std::size_t>(current_frame().mesh)];
  const std::size_t want = per_node ? m.nodes : m.cells;
  if (rows != want)
    throw std::invalid_argument(fmt::format("XdmfWriter: field {} has {} entries for {} {}", name,
                                            rows, want, per_node ? "nodes" : "cells"));
}

void XdmfWriter::begin_frame(double t, long step, int mesh)
{
  if (mesh < 0 || static_cast<std::size_t>(mesh) >= meshes_.size())
    throw std::invalid_argument(
        fmt::format("XdmfWriter: frame on mesh {} of {}", mesh, meshes_.size()));
  frames_.push_back({t, step, mesh, {}});
  const std::string g = fmt::format("/step/{}", frames_.size() - 1);
  ensure_groups(file_, g + "/");
  hid_t grp = H5Gopen2(file_, g.c_str(), H5P_DEFAULT);
  hid_t scalar = H5Screate(H5S_SCALAR);
  auto attr = [&](const char* name, hid_t type, hid_t mem, const void* value)
  {
    hid_t a = H5Acreate2(grp, name, type, scalar, H5P_DEFAULT, H5P_DEFAULT);
    check(H5Awrite(a, mem, value), std::string("write attribute ") + name);
    H5Aclose(a);
  };
  const std::int64_t st = step;
  const std::int32_t me = mesh;
  attr("time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &t);
  attr("step", H5T_STD_I64LE, H5T_NATIVE_INT64, &st);
  attr("mesh", H5T_STD_I32LE, H5T_NATIVE_INT32, &me);
  H5Sclose(scalar);
  H5Gclose(grp);
}

void XdmfWriter::node_vector(const std::string& name, std::span<const double> v2)
{
  node_vector(name, v2, 2);
}

void XdmfWriter::node_vector(const std::string& name, std::span<const double> v, int components)
{
  if (components != 2 && components != 3)
    throw std::invalid_argument(
        fmt::format("XdmfWriter: node vector {} with {} components (2 or 3)", name, components));
  const auto nc = static_cast<std::size_t>(components);
  const std::size_t n = v.size() / nc;
  check_rows(name, n, true);
  if (v.size() != n * nc)
    throw std::invalid_argument(fmt::format(
        "XdmfWriter: node vector {}: {} values are not {} per node", name, v.size(), nc));
  const std::string path = fmt::format("/step/{}/{}", frames_.size() - 1, name);
  if (components == 3)
    write_dataset(path, v.data(), n, 3);
  else
  {
    std::vector<double> v3(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      v3[3 * i] = v[2 * i], v3[3 * i + 1] = v[2 * i + 1];
    write_dataset(path, v3.data(), n, 3);
  }
  current_frame().attributes.push_back({name, "Vector", "Node", n, 3});
}

void XdmfWriter::cell_tensor(const std::string& name, std::span<const double> t3)
{
  const std::size_t n = t3.size() / 3;
  check_rows(name, n, false);
  std::vector<double> t6(6 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
  {
    t6[6 * i] = t3[3 * i];
    t6[6 * i + 1] = t3[3 * i + 1];
    t6[6 * i + 3] = t3[3 * i + 2];
  }
  write_dataset(fmt::format("/step/{}/{}", frames_.size() - 1, name), t6.data(), n, 6);
  current_frame().attributes.push_back({name, "Tensor6", "Cell", n, 6});
}

void XdmfWriter::cell_tensor6(const std::string& name, std::span<const double> t6)
{
  const std::size_t n = t6.size() / 6;
  check_rows(name, n, false);
  if (t6.size() != 6 * n)
    throw std::invalid_argument(
        fmt::format("XdmfWriter: cell tensor {}: {} values are not 6 per cell", name, t6.size()));
  write_dataset(fmt::format("/step/{}/{}", frames_.size() - 1, name), t6.data(), n, 6);
  current_frame().attributes.push_back({name, "Tensor6", "Cell", n, 6});
}

void XdmfWriter::cell_scalar(const std::string& name, std::span<const double> s)
{
  check_rows(name, s.size(), false);
  write_dataset(fmt::format("/step/{}/{}", frames_.size() - 1, name), s.data(), s.size(), 1);
  current_frame().attributes.push_back({name, "Scalar", "Cell", s.size(), 1});
}

void XdmfWriter::begin_point_frame(double t, long step, std::span<const double> x2, int components)
{
  if (components != 2 && components != 3)
    throw std::invalid_argument("begin_point_frame: 2 or 3 components per point");
  const std::size_t n = x2.size() / static_cast<std::size_t>(components);
  point_frames_.push_back({t, step, n, {}});
  const std::string g = fmt::format("/bonds/{}", point_frames_.size() - 1);
  std::vector<double> x3(3 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < components; ++d)
      x3[3 * i + d] = x2[components * i + d];
  write_dataset(g + "/geometry", x3.data(), n, 3);
}

void XdmfWriter::point_scalar(const std::string& name, std::span<const double> v)
{
  write_dataset(fmt::format("/bonds/{}/{}", point_frames_.size() - 1, name), v.data(), v.size(), 1);
  point_frames_.back().scalars.push_back(name);
}

std::string XdmfWriter::points_xdmf_text() const
{
  const std::string h5 = h5_.filename().string();
  std::string s = "<?xml version=\"1.0\"?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
                  "    <Grid Name=\"bonds\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < point_frames_.size(); ++i)
  {
    const auto& f = point_frames_[i];
    s += fmt::format("      <Grid Name=\"bonds_{}\" GridType=\"Uniform\">\n", f.step);
    s += fmt::format("        <Time Value=\"{:.17g}\"/>\n", f.t);
    s += fmt::format("        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" "
                     "NodesPerElement=\"1\"/>\n",
                     f.points);
    s += fmt::format("        <Geometry GeometryType=\"XYZ\">\n"
                     "          <DataItem Dimensions=\"{} 3\" NumberType=\"Float\" "
                     "Precision=\"8\" Format=\"HDF\">{}:/bonds/{}/geometry</DataItem>\n"
                     "        </Geometry>\n",
                     f.points, h5, i);
    for (const auto& a : f.scalars)
      s += fmt::format("        <Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Node\">\n"
                       "          <DataItem Dimensions=\"{}\" NumberType=\"Float\" "
                       "Precision=\"8\" Format=\"HDF\">{}:/bonds/{}/{}</DataItem>\n"
                       "        </Attribute>\n",
                       a, f.points, h5, i, a);
    s += "      </Grid>\n";
  }
  s += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s;
}

void XdmfWriter::end_frame()
{
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush " + h5_.string());
}

std::string XdmfWriter::xdmf_text() const
{
  const std::string h5 = h5_.filename().string();
  std::string s = "<?xml version=\"1.0\"?>\n"
                  "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
                  "  <Domain>\n"
                  "    <Grid Name=\"fdem\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < frames_.size(); ++i)
  {
    const auto& f = frames_[i];
    const auto& m = meshes_[static_cast<std::size_t>(f.mesh)];
    s += fmt::format("      <Grid Name=\"step_{}\" GridType=\"Uniform\">\n", f.step);
    s += fmt::format("        <Time Value=\"{:.17g}\"/>\n", f.t);
    if (m.npc > 0)
      s += fmt::format("        <Topology TopologyType=\"{}\" NumberOfElements=\"{}\" "
                       "NodesPerElement=\"{}\">\n"
                       "          <DataItem Dimensions=\"{} {}\" NumberType=\"Int\" "
                       "Precision=\"4\" Format=\"HDF\">{}:/mesh/{}/topology</DataItem>\n"
                       "        </Topology>\n",
                       m.topology, m.cells, m.npc, m.cells, m.npc, h5, f.mesh);
    else
      s += fmt::format("        <Topology TopologyType=\"Mixed\" NumberOfElements=\"{}\">\n"
                       "          <DataItem Dimensions=\"{}\" NumberType=\"Int\" "
                       "Precision=\"4\" Format=\"HDF\">{}:/mesh/{}/topology</DataItem>\n"
                       "        </Topology>\n",
                       m.cells, m.length, h5, f.mesh);
    s += fmt::format("        <Geometry GeometryType=\"{}\">\n"
                     "          <DataItem Dimensions=\"{} {}\" NumberType=\"Float\" "
                     "Precision=\"8\" Format=\"HDF\">{}:/mesh/{}/geometry</DataItem>\n"
                     "        </Geometry>\n",
                     m.gdim == 3 ? "XYZ" : "XY", m.nodes, m.gdim, h5, f.mesh);
    s += fmt::format("        <Attribute Name=\"part\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
                     "          <DataItem Dimensions=\"{}\" NumberType=\"Int\" Precision=\"4\" "
                     "Format=\"HDF\">{}:/mesh/{}/part</DataItem>\n"
                     "        </Attribute>\n",
                     m.cells, h5, f.mesh);
    if (m.npc == 0)
      s += fmt::format("        <Attribute Name=\"cell_type\" AttributeType=\"Scalar\" "
                       "Center=\"Cell\">\n"
                       "          <DataItem Dimensions=\"{}\" NumberType=\"Int\" Precision=\"4\" "
                       "Format=\"HDF\">{}:/mesh/{}/cell_type</DataItem>\n"
                       "        </Attribute>\n",
                       m.cells, h5, f.mesh);
    for (const auto& a : f.attributes)
    {
      const std::string dims =
          a.cols > 1 ? fmt::format("{} {}", a.rows, a.cols) : fmt::format("{}", a.rows);
      s += fmt::format("        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">\n"
                       "          <DataItem Dimensions=\"{}\" NumberType=\"Float\" "
                       "Precision=\"8\" Format=\"HDF\">{}:/step/{}/{}</DataItem>\n"
                       "        </Attribute>\n",
                       a.name, a.type, a.center, dims, h5, i, a.name);
    }
    s += "      </Grid>\n";
  }
  s += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s;
}

void XdmfWriter::finalize()
{
  if (finalized_)
    return;
  check(H5Fclose(file_), "close " + h5_.string());
  file_ = -1;
  std::filesystem::rename(part_path(h5_), h5_);
  write_file_atomic(xdmf_, xdmf_text());
  if (!point_frames_.empty())
    write_file_atomic(dir_ / (stem_ + "_bonds.xdmf"), points_xdmf_text());
  finalized_ = true;
}

} // namespace fdem::io
