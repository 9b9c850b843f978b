#pragma once
/// Bit spreading for Morton (Z-order) keys: the locality order of cells
/// (mesh/mesh.h) and the hashed grid of the contact broad phase
/// (contact/contact_geometry.h).

#include <cstdint>

namespace fdem::mesh
{

/// Spread the low 32 bits of v over the even bits of the result (2D Morton).
inline std::uint64_t spread_bits_2(std::uint64_t v)
{
  v &= 0xFFFFFFFFULL;
  v = (v | (v << 16)) & 0x0000FFFF0000FFFFULL;
  v = (v | (v << 8)) & 0x00FF00FF00FF00FFULL;
  v = (v | (v << 4)) & 0x0F0F0F0F0F0F0F0FULL;
  v = (v | (v << 2)) & 0x3333333333333333ULL;
  v = (v | (v << 1)) & 0x5555555555555555ULL;
  return v;
}

/// Spread the low 21 bits of v over every third bit (3D Morton).
inline std::uint64_t spread_bits_3(std::uint64_t v)
{
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

} // namespace fdem::mesh
