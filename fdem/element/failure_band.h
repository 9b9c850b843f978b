#pragma once
/// The crack band of an element with a failure model, shared by the 2D and
/// 3D element sets: its band widths per mode (paper eq 20, or the width
/// across the crack) and the check that the local softening law does not
/// snap back in it.

#include "element/section.h"

#include <cstdint>
#include <span>
#include <string>

namespace fdem::element
{

/// Throws InputError ("source: part 'name': why") when the failure model
/// of section sec refuses its strengths (material::hoffman_problem).
void check_failure_model(const Section& sec, const std::string& source);

/// cos and sin of the section's ply angle (the fibre direction in the xy
/// plane).
void ply_direction(const SectionFailure& f, double& c, double& s);

/// The band widths of one element of a section with a failure model,
/// lc[0] for fibre failure and lc[1] for matrix cracks: with
/// f.projected_band the element's extent along the crack normal of the
/// mode (the fibre direction for fibre failure, across it in the ply plane
/// for matrix cracks), else `fallback` (sqrt(A) in 2D, cbrt(V) in 3D). x
/// holds `dim` coordinates per node, nodes the element's nodes.
void band_widths(const SectionFailure& f, std::span<const double> x, int dim,
                 std::span<const std::int32_t> nodes, double fallback, double lc[2]);

/// Throws InputError when the softening of a mode would snap back in
/// element e of section sec (its band width lc[mode] not below the largest
/// for the mode's fracture energy, material::max_band_width), naming the
/// part, the element and its centroid, the band width (`fallback_name`:
/// how it is measured without projected_band) and the limit.
void check_band(const Section& sec, std::int32_t e, const double lc[2], std::span<const double> x,
                int dim, std::span<const std::int32_t> nodes, const std::string& source,
                const char* fallback_name);

} // namespace fdem::element
