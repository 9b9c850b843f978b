#include "element/element_set.h"

#include "element/solid3d.h"
#include "element/tri3_plane_stress.h"

#include <fmt/format.h>

#include <stdexcept>

namespace fdem::element
{

std::unique_ptr<ElementSet> ElementSet::make(int dim)
{
  if (dim == 2)
    return std::make_unique<Tri3PlaneStress>();
  if (dim == 3)
    return std::make_unique<Solid3D>();
  throw std::invalid_argument(fmt::format("ElementSet::make: no element set of dimension {}", dim));
}

void Tri3PlaneStress::build(const CellMesh& mesh, std::span<const Section> sections,
                            const std::string& source, bool finite)
{
  if (mesh.dim != 2)
    throw std::invalid_argument("Tri3PlaneStress::build: a 2D mesh is needed");
  build(mesh.x, mesh.cells, mesh.section_of_cell, sections, source, finite);
}

void Solid3D::build(const CellMesh& mesh, std::span<const Section> sections,
                    const std::string& source, bool finite)
{
  if (mesh.dim != 3)
    throw std::invalid_argument("Solid3D::build: a 3D mesh is needed");
  if (has_failure_)
    prev_first_ = first_points();
  else
    prev_first_.clear();
  build(mesh.x, mesh.cells, mesh.offsets, mesh.types, mesh.section_of_cell, sections, source,
        finite);
}

void Solid3D::inherit_failure_state(MaterialState& st, const MaterialState& old,
                                    std::span<const std::int32_t> parent) const
{
  bool identity = parent.size() == prev_first_.size();
  for (std::size_t c = 0; identity && c < parent.size(); ++c)
    identity = parent[c] == static_cast<std::int32_t>(c);
  if (identity && old.points() == st.points())
    inherit_failure_state(st, old);
  else
    inherit_failure_state(st, old, prev_first_, parent);
}

} // namespace fdem::element
