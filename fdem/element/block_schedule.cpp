#include "element/block_schedule.h"

#include <algorithm>

namespace fdem::element
{

BlockSchedule make_block_schedule(std::span<const std::int32_t> conn, int nodes_per_element,
                                  std::int32_t num_nodes, std::int32_t block_size)
{
  BlockSchedule s;
  s.block_size = block_size;
  const auto ne = static_cast<std::int32_t>(conn.size() / nodes_per_element);
  s.num_elements = ne;
  const std::int32_t nb = (ne + block_size - 1) / block_size;
  if (nb == 0)
  {
    s.colour_offsets = {0};
    return s;
  }

  // node -> blocks touching it (CSR)
  std::vector<std::int32_t> count(num_nodes + 1, 0);
  std::vector<std::int32_t> last(num_nodes, -1);
  for (std::int32_t b = 0; b < nb; ++b)
  {
    const std::int32_t e1 = std::min(ne, (b + 1) * block_size);
    for (std::int32_t e = b * block_size; e < e1; ++e)
      for (int k = 0; k < nodes_per_element; ++k)
      {
        const std::int32_t n = conn[e * nodes_per_element + k];
        if (last[n] != b)
          last[n] = b, ++count[n + 1];
      }
  }
  for (std::int32_t n = 0; n < num_nodes; ++n)
    count[n + 1] += count[n];
  std::vector<std::int32_t> node_blocks(count[num_nodes]);
  std::vector<std::int32_t> fill(count.begin(), count.end() - 1);
  std::fill(last.begin(), last.end(), -1);
  for (std::int32_t b = 0; b < nb; ++b)
  {
    const std::int32_t e1 = std::min(ne, (b + 1) * block_size);
    for (std::int32_t e = b * block_size; e < e1; ++e)
      for (int k = 0; k < nodes_per_element; ++k)
      {
        const std::int32_t n = conn[e * nodes_per_element + k];
        if (last[n] != b)
          last[n] = b, node_blocks[fill[n]++] = b;
      }
  }

  // Greedy colouring of blocks.
  std::vector<std::int32_t> colour(nb, -1);
  std::vector<std::int32_t> mark; // mark[c] == b: colour c used by a neighbour of b
  int ncol = 0;
  std::fill(last.begin(), last.end(), -1);
  for (std::int32_t b = 0; b < nb; ++b)
  {
    const std::int32_t e1 = std::min(ne, (b + 1) * block_size);
    for (std::int32_t e = b * block_size; e < e1; ++e)
      for (int k = 0; k < nodes_per_element; ++k)
      {
        const std::int32_t n = conn[e * nodes_per_element + k];
        if (last[n] == b)
          continue;
        last[n] = b;
        for (std::int32_t i = count[n]; i < count[n + 1]; ++i)
        {
          const std::int32_t c = colour[node_blocks[i]];
          if (c >= 0)
            mark[c] = b;
        }
      }
    int c = 0;
    while (c < ncol && mark[c] == b)
      ++c;
    if (c == ncol)
    {
      ++ncol;
      mark.push_back(-1);
    }
    colour[b] = c;
  }

  s.colour_offsets.assign(ncol + 1, 0);
  for (std::int32_t b = 0; b < nb; ++b)
    ++s.colour_offsets[colour[b] + 1];
  for (int c = 0; c < ncol; ++c)
    s.colour_offsets[c + 1] += s.colour_offsets[c];
  s.blocks.resize(nb);
  std::vector<std::int32_t> pos(s.colour_offsets.begin(), s.colour_offsets.end() - 1);
  for (std::int32_t b = 0; b < nb; ++b)
    s.blocks[pos[colour[b]]++] = b;
  return s;
}

} // namespace fdem::element
