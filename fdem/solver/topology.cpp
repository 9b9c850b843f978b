#include "solver/topology.h"

#include "core/error.h"
#include "element/solid3d.h"
#include "element/tri3_plane_stress.h"
#include "mesh/bodies.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace fdem::solver
{

void Topology::init(const model::Model& model, const MeshRef& mesh)
{
  model_ = &model;
  dim_ = mesh.dim;
  forms_cracks_ = false;
  for (const auto& sec : model.sections)
    forms_cracks_ =
        forms_cracks_ || (sec.failure.enabled && sec.failure.crack != mesh::CrackMethod::none);
  if (dim_ == 3)
  {
    // 3D cracks: node separation, or the 2D splitting scheme extruded
    // through plies of one wedge layer; one method per model.
    bool sep = false, spl = false;
    for (const auto& sec : model.sections)
      if (sec.failure.enabled)
      {
        sep = sep || sec.failure.crack == mesh::CrackMethod::separate;
        spl = spl || sec.failure.crack == mesh::CrackMethod::split;
      }
    if (sep && spl)
      throw InputError(fmt::format("{}: parts use both crack = \"split\" and \"separate\"; a 3D "
                                   "model forms its cracks one way",
                                   model.file));
    if (spl)
      if (const auto why = mesh::split_wedges_problem(mesh.x, mesh.cells, mesh.offsets, mesh.types);
          !why.empty())
        throw InputError(fmt::format("{}: crack = \"split\" needs plies of one wedge layer each, "
                                     "extruded along +z ({}: {}); use \"separate\"",
                                     model.file, model.mesh.source, why));
    method_3d_ = mesh::CrackMethod::none;
    for (const auto& sec : model.sections)
      if (sec.failure.enabled && sec.failure.crack != mesh::CrackMethod::none)
      {
        method_3d_ = sec.failure.crack;
        break;
      }
  }
  const auto nc = static_cast<std::size_t>(mesh.num_cells());
  crack_edges_.assign(nc, 0);
  crack_group_.assign(nc, -1);
  cells_at_renumber_ = mesh.num_cells();
  count_fragments(mesh);
}

void Topology::count_fragments(const MeshRef& mesh)
{
  const auto nn = mesh.num_nodes();
  fragments_ = dim_ == 2 ? mesh::connected_components(mesh.cells, nn, fragment_)
                         : mesh::connected_components(mesh.cells, mesh.offsets, nn, fragment_);
}

void Topology::count_batch(const mesh::TopologyChange& change)
{
  stats_.batches += 1;
  stats_.cracks += static_cast<long>(change.cracked.size());
  stats_.splits += change.splits;
  stats_.along_edges += change.along_edges;
  stats_.refused += change.refused;
  stats_.separated_nodes += change.separated_nodes;
  stats_.detached += change.detached;
}

bool Topology::same_as_deferred(const CrackPlan& plan, int mesh_version) const
{
  std::vector<std::int32_t> cells;
  for (const auto* list : {&plan.split, &plan.separate})
    for (const auto& r : *list)
      cells.push_back(r.cell);
  std::sort(cells.begin(), cells.end());
  return deferred_version_ == mesh_version && cells == deferred_cells_;
}

void Topology::defer(std::vector<std::int32_t> cells, int mesh_version)
{
  deferred_cells_ = std::move(cells);
  std::sort(deferred_cells_.begin(), deferred_cells_.end());
  deferred_version_ = mesh_version;
}

CrackPlan Topology::plan(const element::ElementSet& set, const element::MaterialState& st,
                         std::span<const std::int32_t> section, std::span<const double> u,
                         int mesh_version)
{
  if (const auto* tri = dynamic_cast<const element::Tri3PlaneStress*>(&set))
    return plan_cells(*tri, st, section, u, mesh_version);
  if (const auto* solids = dynamic_cast<const element::Solid3D*>(&set))
    return plan_cells(*solids, st, section, mesh_version);
  throw std::logic_error("Topology::plan: no crack former for this element set");
}

CrackPlan Topology::plan_cells(const element::Tri3PlaneStress& elements,
                               const element::MaterialState& st,
                               std::span<const std::int32_t> section, std::span<const double> u,
                               int mesh_version)
{
  CrackPlan plan;
  if (st.failed.empty())
    return plan;
  const auto nc = static_cast<std::int32_t>(section.size());
  for (std::int32_t c = 0; c < nc; ++c)
  {
    if (st.failed[c] != 1)
      continue;
    const auto& f = model_->sections[section[c]].failure;
    if (!f.enabled || f.crack == mesh::CrackMethod::none)
      continue;
    if (model_->finite_strain)
    {
      // A failed element whose crack has not come (it waits for one to
      // reach it, or sits at a tip) but that is deformed beyond use
      // (stretch below 1/2 or above 2) is cut free before it can invert.
      double lmin = 1, lmax = 1;
      elements.principal_stretches(c, u, lmin, lmax);
      if (lmin < detach_stretch_min || lmax > detach_stretch_max)
      {
        plan.split.push_back({c, 1.0, 0.0, true});
        continue;
      }
    }
    if (crack_group_[c] >= 0)
      continue;
    // Matrix cracks run along the fibres. A fibre crack runs normal to the
    // largest principal stress; the stress of a failed element is zero, so
    // the principal direction of its plastic strain (the smeared opening,
    // which grew along that stress) stands in for it.
    double th = f.angle_deg * std::numbers::pi / 180;
    if (st.mode[c] == static_cast<std::uint8_t>(material::FailureMode::fibre))
    {
      const double* ep = st.strain_of(static_cast<std::size_t>(c));
      th += 0.5 * std::atan2(ep[2], ep[0] - ep[1]) + 0.5 * std::numbers::pi;
    }
    (f.crack == mesh::CrackMethod::split ? plan.split : plan.separate)
        .push_back({c, std::cos(th), std::sin(th)});
  }
  // Nothing new since the last attempt (same failed cells, all deferred,
  // same mesh): a crack can only reach them after the mesh has changed.
  if (!plan.empty() && same_as_deferred(plan, mesh_version))
    return {};
  return plan;
}

CrackPlan Topology::plan_cells(const element::Solid3D& solids, const element::MaterialState& st,
                               std::span<const std::int32_t> section, int mesh_version)
{
  CrackPlan plan;
  if (!solids.has_failure())
    return plan;
  {
    const auto& f = st.failed;
    if (std::find(f.begin(), f.end(), std::uint8_t{1}) == f.end())
      return plan;
  }
  // Per-cell scratch kept between steps: once a crack has a failed tip
  // this runs every step.
  const auto nc = section.size();
  auto& soft = cell_scratch_[0];
  auto& failed = cell_scratch_[1];
  auto& mode = cell_scratch_[2];
  for (auto* v : {&soft, &failed, &mode})
    v->resize(nc);
  solids.cell_failure(st, soft, failed, mode);
  auto& requests = method_3d_ == mesh::CrackMethod::split ? plan.split : plan.separate;
  for (const auto& grp : solids.groups())
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      if (failed[c] != 1 || crack_group_[c] >= 0)
        continue;
      const auto& f = model_->sections[section[c]].failure;
      if (!f.enabled || f.crack == mesh::CrackMethod::none)
        continue;
      // As in 2D: matrix cracks along the fibres; fibre cracks normal to the
      // largest in-plane principal plastic strain (material axes, averaged
      // over the cell's points).
      double th = f.angle_deg * std::numbers::pi / 180;
      if (mode[c] == static_cast<double>(material::FailureMode::fibre))
      {
        double ep[3] = {0, 0, 0};
        for (int q = 0; q < grp.ngp; ++q)
        {
          const double* p = st.strain_of(static_cast<std::size_t>(grp.gp_offset) + e * grp.ngp + q);
          ep[0] += p[0], ep[1] += p[1], ep[2] += p[3];
        }
        th += 0.5 * std::atan2(ep[2], ep[0] - ep[1]) + 0.5 * std::numbers::pi;
      }
      requests.push_back({c, std::cos(th), std::sin(th)});
    }
  // Nothing new since the last attempt (the same failed cells, all
  // deferred, the same mesh): a crack can only reach them after a change.
  if (!plan.empty() && same_as_deferred(plan, mesh_version))
    return {};
  return plan;
}

std::optional<mesh::TopologyChange> Topology::change(const MeshRef& mesh, const CrackPlan& plan,
                                                     int mesh_version)
{
  if (plan.empty())
    return std::nullopt;
  return dim_ == 3 ? change_3d(mesh, plan, mesh_version) : change_2d(mesh, plan, mesh_version);
}

std::optional<mesh::TopologyChange> Topology::change_2d(const MeshRef& mesh, const CrackPlan& plan,
                                                        int mesh_version)
{
  const auto nc = mesh.num_cells();
  const auto old_nodes = mesh.num_nodes();
  mesh::TopologyChange change;
  requested_.assign(static_cast<std::size_t>(nc), 0);
  for (const auto* list : {&plan.split, &plan.separate})
  {
    if (list->empty())
      continue;
    mesh::CrackOptions opt;
    opt.method = list == &plan.split ? mesh::CrackMethod::split : mesh::CrackMethod::separate;
    auto ch = mesh::form_cracks(mesh.x, mesh.cells, crack_edges_, *list, opt);
    for (const auto& r : *list)
      requested_[r.cell] = r.detach ? 2 : 1;
    for (const auto c : ch.deferred)
      requested_[c] = 0;
    if (change.cell_parent.empty())
      change = std::move(ch);
    else
    {
      // Compose the second batch with the first: its old cells are the
      // first's new ones, its new nodes come after the first's.
      for (auto& p : ch.cell_parent)
        p = change.cell_parent[p];
      change.cell_parent = std::move(ch.cell_parent);
      change.new_nodes.insert(change.new_nodes.end(), ch.new_nodes.begin(), ch.new_nodes.end());
      change.cracked.insert(change.cracked.end(), ch.cracked.begin(), ch.cracked.end());
      change.deferred.insert(change.deferred.end(), ch.deferred.begin(), ch.deferred.end());
      change.splits += ch.splits, change.along_edges += ch.along_edges;
      change.refused += ch.refused, change.separated_nodes += ch.separated_nodes;
      change.detached += ch.detached;
    }
  }
  change.num_old_nodes = old_nodes;
  change.num_old_cells = nc;
  if (change.cracked.empty() && change.refused == 0 && change.detached == 0)
  {
    // All deferred: the mesh is unchanged; wait for it to change.
    defer(change.deferred, mesh_version);
    return std::nullopt;
  }
  // Every cracked cell gets a crack group, and so does a refused one (so
  // that it is not asked again every step; it stays failed, without
  // stress). Deferred cells are asked again when the mesh has changed.
  std::vector<std::int32_t> group_of_old(crack_group_.begin(), crack_group_.end());
  for (std::int32_t c = 0; c < nc; ++c)
    if (requested_[c] && group_of_old[c] < 0)
      group_of_old[c] = next_crack_group_++;
  count_batch(change);
  const std::size_t ncell = change.cell_parent.size();
  crack_group_.resize(ncell);
  for (std::size_t c = 0; c < ncell; ++c)
    crack_group_[c] = group_of_old[change.cell_parent[c]];
  crack_edges_.shrink_to_fit();
  crack_group_.shrink_to_fit();
  return change;
}

std::optional<mesh::TopologyChange> Topology::change_3d(const MeshRef& mesh, const CrackPlan& plan,
                                                        int mesh_version)
{
  // One method per change: the model's (plan), or the caller's.
  if (!plan.split.empty() && !plan.separate.empty())
    throw std::logic_error("Topology::change: a 3D change forms its cracks one way");
  const bool split = !plan.split.empty();
  split_3d_ = split;
  const auto& requests = split ? plan.split : plan.separate;
  auto change = split ? mesh::split_wedges_3d(mesh.x, mesh.cells, mesh.offsets, mesh.types,
                                              crack_edges_, requests)
                      : mesh::separate_faces_3d(mesh.x, mesh.cells, mesh.offsets, mesh.types,
                                                crack_edges_, requests);
  const auto nc = static_cast<std::int32_t>(change.cell_parent.size());
  // Splitting defers a cell that touches neither a crack tip nor the free
  // boundary (as in 2D): it is asked again once the mesh has changed. With
  // all deferred nothing changed: wait.
  if (change.cracked.empty() && change.refused == 0)
  {
    defer(change.deferred, mesh_version);
    return std::nullopt;
  }
  // Every other request gets a crack group, formed or refused (it is not
  // asked again; a refused cell stays failed, without stress); deferred
  // cells (splitting: not yet at a tip or the boundary; node separation:
  // beside a crack, which carries their opening) get none and are asked
  // again after the next change; the new cells of a split take their
  // parent's group.
  crack_group_.resize(static_cast<std::size_t>(nc), -1);
  std::vector<std::uint8_t> wait(static_cast<std::size_t>(change.num_old_cells), 0);
  for (const auto c : change.deferred)
    wait[c] = 1;
  for (const auto& r : requests)
    if (crack_group_[r.cell] < 0 && !wait[r.cell])
      crack_group_[r.cell] = next_crack_group_++;
  for (std::int32_t c = change.num_old_cells; c < nc; ++c)
    crack_group_[c] = crack_group_[change.cell_parent[c]];
  count_batch(change);
  crack_edges_.shrink_to_fit();
  crack_group_.shrink_to_fit();
  return change;
}

std::vector<std::int32_t> Topology::opened(const MeshRef& mesh, const mesh::TopologyChange& change,
                                           std::span<const std::uint8_t> failed)
{
  return dim_ == 3 ? opened_3d(mesh, change, failed) : opened_2d(mesh, change, failed);
}

std::vector<std::int32_t> Topology::opened_2d(const MeshRef& mesh,
                                              const mesh::TopologyChange& change,
                                              std::span<const std::uint8_t> failed)
{
  // When the crack segment of a failed element is open along its whole
  // length (a boundary edge whose two end nodes are separated: the crack
  // goes on beyond it at both ends, or reaches the free boundary), the
  // crack carries the opening there: all pieces of the element become
  // elastic again, stress-free at this instant (set_cracked). At a crack
  // tip the element stays failed, as in the smeared crack band. An end node
  // is separated when its cells no longer close around it: at a tip they
  // still span 2 pi (reference configuration).
  const auto& cells = mesh.cells;
  const std::size_t ncell = change.cell_parent.size();
  const auto nn = mesh.num_nodes();
  const auto boundary_bits = mesh::boundary_edge_bits(cells, nn);
  const auto angle = mesh::node_angle_sums(mesh.x, cells);
  auto separated = [&](std::int32_t n) { return angle[n] < 2 * std::numbers::pi * (1 - 1e-9); };
  std::vector<std::uint8_t> open_group(static_cast<std::size_t>(next_crack_group_), 0);
  for (std::size_t c = 0; c < ncell; ++c)
    if (crack_group_[c] >= 0)
      for (int k = 0; k < 3; ++k)
        if ((crack_edges_[c] & boundary_bits[c]) >> k & 1u && separated(cells[3 * c + k]) &&
            separated(cells[3 * c + (k + 1) % 3]))
          open_group[crack_group_[c]] = 1;
  // The wake: a failed element with no crack of its own that touches an
  // open crack face (a separated node on a crack) is relieved by that
  // crack; it becomes elastic again the same way (else it would stay a
  // stress-free element hanging on a fragment, free to invert). So does a
  // detached cell, free now.
  std::vector<std::uint8_t> open_face_node(static_cast<std::size_t>(nn), 0);
  for (std::size_t c = 0; c < ncell; ++c)
    for (int k = 0; k < 3; ++k)
      if (crack_edges_[c] >> k & 1u)
        for (const std::int32_t n : {cells[3 * c + k], cells[3 * c + (k + 1) % 3]})
          open_face_node[n] = separated(n) ? 1 : 0;
  std::vector<std::int32_t> out;
  for (std::size_t c = 0; c < ncell && !failed.empty(); ++c)
  {
    if (failed[c] != 1)
      continue;
    bool open = requested_[change.cell_parent[c]] == 2 ||
                (crack_group_[c] >= 0 && open_group[crack_group_[c]]);
    if (crack_group_[c] < 0)
      for (int k = 0; k < 3 && !open; ++k)
        open = open_face_node[cells[3 * c + k]] != 0;
    if (!open)
      continue;
    if (crack_group_[c] < 0)
    {
      crack_group_[c] = next_crack_group_++;
      ++stats_.wake;
    }
    out.push_back(static_cast<std::int32_t>(c));
    ++stats_.opened;
  }
  return out;
}

std::vector<std::int32_t> Topology::opened_3d(const MeshRef& mesh,
                                              const mesh::TopologyChange& change,
                                              std::span<const std::uint8_t> failed)
{
  // A failed cell with an open crack face (both sides separated) is
  // cracked: elastic again about its plastic strain (the crack carries the
  // opening); so is a failed cell of the wake that touches an open crack
  // face. At a tip the crack face is still shared and the cell stays failed.
  // A crack face is open along its whole extent when it is no longer
  // shared and every node of it is separated (it has copies) or on the
  // free lateral boundary (as in 2D: a crack face ending at a tip, whose
  // tip nodes are still shared, is not open yet).
  const auto& cells = mesh.cells;
  const auto& offsets = mesh.offsets;
  const auto& types = mesh.types;
  const bool split = split_3d_;
  const auto nc = static_cast<std::int32_t>(change.cell_parent.size());
  const auto nn = static_cast<std::size_t>(mesh.num_nodes());
  node_separated_.resize(nn, 0);
  for (std::size_t k = 0; k < change.new_nodes.size(); ++k)
    if (change.new_nodes[k].copy())
      node_separated_[change.new_nodes[k].a] = node_separated_[change.num_old_nodes + k] = 1;
  auto open = mesh::open_crack_faces(cells, offsets, types, crack_edges_);
  // fn(f, node) for every node of every open crack face f of cell c.
  auto for_open_face_nodes = [&](std::int32_t c, auto&& fn)
  {
    if (!open[c])
      return;
    const auto& ft = mesh::faces_of(types[c]);
    for (int f = 0; f < ft.count; ++f)
      if (open[c] >> f & 1u)
        for (int j = 0; j < 4; ++j)
          if (ft.nodes[f][j] >= 0)
            fn(f, cells[offsets[c] + ft.nodes[f][j]]);
  };
  if (split)
  {
    std::vector<std::uint8_t> free_side(nn, 0);
    const auto bf =
        mesh::extract_boundary_faces(cells, offsets, types, static_cast<std::int32_t>(nn));
    for (std::int32_t f = 0; f < bf.num_faces(); ++f)
    {
      const std::int32_t c = bf.face_cell[f];
      const std::int32_t* q = &bf.faces[4 * static_cast<std::size_t>(f)];
      if (q[3] < 0)
        continue; // a triangle: a ply's top or bottom
      bool flagged = false;
      const auto& ft = mesh::faces_of(types[c]);
      for (int g = 0; g < ft.count && !flagged; ++g)
        if (crack_edges_[c] >> g & 1u)
        {
          bool same = true;
          for (int j = 0; j < 4 && same; ++j)
            same = cells[offsets[c] + ft.nodes[g][j]] == q[j];
          flagged = same;
        }
      if (!flagged)
        for (int j = 0; j < 4; ++j)
          free_side[q[j]] = 1;
    }
    for (std::int32_t c = 0; c < nc; ++c)
      for_open_face_nodes(c,
                          [&](int f, std::int32_t m)
                          {
                            if (!node_separated_[m] && !free_side[m])
                              open[c] = static_cast<std::uint8_t>(open[c] & ~(1u << f));
                          });
  }
  std::vector<std::uint8_t> open_node(nn, 0);
  for (std::int32_t c = 0; c < nc; ++c)
    for_open_face_nodes(c, [&](int, std::int32_t m) { open_node[m] = 1; });
  // As in 2D: a crack group is open when one of its cells has an open crack
  // face; then all its cells (the pieces of a split cell) are cracked. A
  // failed cell without a crack of its own that touches an open crack face
  // is relieved by it (the wake). At a tip the face is still shared, and
  // the cell stays failed, as in the smeared band.
  std::vector<std::uint8_t> open_group(static_cast<std::size_t>(next_crack_group_), 0);
  for (std::int32_t c = 0; c < nc; ++c)
    if (open[c] && crack_group_[c] >= 0)
      open_group[crack_group_[c]] = 1;
  std::vector<std::int32_t> out;
  for (std::int32_t c = 0; c < nc && !failed.empty(); ++c)
  {
    if (failed[c] != 1)
      continue;
    bool relieved = crack_group_[c] >= 0 && open_group[crack_group_[c]];
    // Splitting: only a cell without a crack of its own is relieved by
    // touching an open face (its tip pieces stay failed, as in 2D). Node
    // separation cuts along faces only, so every failed cell touching an
    // open face is relieved: left failed at a tip, a cell under load (the
    // crushed zone of the plate case) collapses without stress.
    for (std::int32_t i = offsets[c]; i < offsets[c + 1] && !relieved; ++i)
      relieved = (!split || crack_group_[c] < 0) && open_node[cells[i]] != 0;
    if (!relieved)
      continue;
    if (crack_group_[c] < 0)
    {
      crack_group_[c] = next_crack_group_++;
      ++stats_.wake;
    }
    out.push_back(c);
    ++stats_.opened;
  }
  return out;
}

void Topology::renumbered(std::span<const std::int32_t> order)
{
  auto per_cell = [&](auto& v)
  {
    auto w = v;
    for (std::size_t i = 0; i < order.size(); ++i)
      w[i] = v[order[i]];
    v.swap(w);
  };
  per_cell(crack_edges_), per_cell(crack_group_);
  deferred_version_ = -1;
  cells_at_renumber_ = static_cast<std::int32_t>(order.size());
}

void Topology::split_at_centroid(std::int32_t c)
{
  const unsigned flags = crack_edges_[c];
  crack_edges_[c] = static_cast<std::uint8_t>(flags & 1u);
  crack_edges_.insert(crack_edges_.end(), {static_cast<std::uint8_t>((flags >> 1) & 1u),
                                           static_cast<std::uint8_t>((flags >> 2) & 1u)});
  crack_group_.insert(crack_group_.end(), {crack_group_[c], crack_group_[c]});
  fragment_.insert(fragment_.end(), {fragment_[c], fragment_[c]});
}

std::size_t Topology::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  std::size_t m = b(crack_edges_) + b(crack_group_) + b(requested_) + b(node_separated_) +
                  b(deferred_cells_) + b(fragment_);
  for (const auto& v : cell_scratch_)
    m += b(v);
  return m;
}

} // namespace fdem::solver
