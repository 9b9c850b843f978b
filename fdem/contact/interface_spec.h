#pragma once
/// A bonded interface between two bodies as the model file gives it: the
/// cohesive law, the search tolerance, the initial crack (2D and 3D bonds
/// take it alike).

#include "contact/cohesive_law.h"

#include <cstdint>
#include <string>
#include <vector>

namespace fdem::contact
{

/// One bonded interface of the model file.
struct InterfaceSpec
{
  std::int32_t body_a = 0, body_b = 0;
  CohesiveLaw law;
  double tolerance = 0;                    ///< largest node-segment distance that bonds, mm
  bool transition = false;                 ///< never fails (FE/DE transition)
  std::vector<std::int32_t> cracked_nodes; ///< nodes whose bonds start failed (sorted)
  std::string name;                        ///< for messages
  std::string crack_where;                 ///< "file:line:col" of initial_crack, for messages
};

} // namespace fdem::contact
