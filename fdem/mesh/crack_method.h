#pragma once
/// How a failed cell's crack is formed (the choice of a section's failure
/// model; the crack formation itself is mesh/crack_former.h).

#include <cstdint>

namespace fdem::mesh
{

enum class CrackMethod : std::uint8_t
{
  none,    ///< failed cells keep their place; no crack is formed
  split,   ///< through the cell, Figure 4
  separate ///< along an existing edge (node separation)
};

} // namespace fdem::mesh
