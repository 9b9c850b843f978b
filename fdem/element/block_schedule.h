#pragma once
/// Race-free, deterministic threading of element loops.
///
/// Elements (stored in a locality-preserving order) are cut into blocks of
/// consecutive elements; blocks are coloured so that two blocks of one colour
/// share no node. A loop runs colour after colour, the blocks of one colour
/// in parallel, each block sequentially. Every node therefore receives its
/// contributions in the same order whatever the number of threads, so the
/// results are bitwise independent of it.

#include <cstdint>
#include <span>
#include <vector>

namespace fdem::element
{

struct BlockSchedule
{
  std::int32_t block_size = 0;
  std::vector<std::int32_t> colour_offsets; ///< into `blocks`, one more than colours
  std::vector<std::int32_t> blocks;         ///< block ids, grouped by colour
  std::int32_t num_elements = 0;

  int num_colours() const { return static_cast<int>(colour_offsets.size()) - 1; }
  std::size_t memory_bytes() const
  {
    return (colour_offsets.capacity() + blocks.capacity()) * sizeof(std::int32_t);
  }
};

/// Colour the blocks of `block_size` consecutive elements of a connectivity
/// with `nodes_per_element` nodes each (greedy, smallest free colour).
BlockSchedule make_block_schedule(std::span<const std::int32_t> conn, int nodes_per_element,
                                  std::int32_t num_nodes, std::int32_t block_size);

} // namespace fdem::element
