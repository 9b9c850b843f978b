#pragma once
/// Named materials read from TOML: the bundled library (paper Tables 1, 2)
/// and materials defined in a model file.

#include "io/toml_reader.h"
#include "material/elastic_material.h"

#include <filesystem>
#include <map>
#include <string>

namespace fdem::material
{

/// Materials by name.
using MaterialLibrary = std::map<std::string, ElasticMaterial>;

/// Parse one material table (keys in docs/model-file.md). Every constant is
/// checked: positive moduli and density, a positive definite stiffness.
ElasticMaterial parse_material(const io::TableReader& t, const std::string& name);

/// The range of every strength (MPa) an input file gives, 1 kPa to 1 TPa:
/// beyond it a failure index (stress / strength)^2 over- or underflows.
inline constexpr double min_strength = 1e-3, max_strength = 1e6;

/// A strength in MPa under `key` (required, or `fallback` when absent):
/// positive and within [min_strength, max_strength], else an InputError.
double read_strength(const io::TableReader& t, std::string_view key);
double read_strength(const io::TableReader& t, std::string_view key, double fallback);

/// The range of every fracture energy (N/mm) an input file gives: 1e-6 N/mm
/// (1 mJ/m^2, below any solid's surface energy) to 1e6 N/mm (1e9 J/m^2,
/// four orders above the toughest metals). Beyond it the cohesive zone
/// length E Gc / strength^2 and the softening strains over- or underflow.
inline constexpr double min_fracture_energy = 1e-6, max_fracture_energy = 1e6;

/// A fracture energy in N/mm under `key` (required), within
/// [min_fracture_energy, max_fracture_energy], else an InputError.
double read_fracture_energy(const io::TableReader& t, std::string_view key);

/// The range of a fibre angle, degrees: any orientation, and no angle whose
/// conversion to radians overflows.
inline constexpr double max_angle = 360;

/// A fibre angle in degrees under `key` (`fallback` when absent), in
/// [-max_angle, max_angle].
double read_angle(const io::TableReader& t, std::string_view key, double fallback);

/// Read a library file whose top-level tables are materials.
MaterialLibrary read_material_library(const std::filesystem::path& file);

/// The bundled library (fdem/data/materials.toml).
std::filesystem::path default_library_path();

/// The materials of a model or case file: its `material_library` (a path
/// relative to `dir`, the file's folder) or the bundled library, then its
/// own `[materials.NAME]` tables, which win.
MaterialLibrary read_file_materials(const io::TableReader& top, const std::filesystem::path& dir);

} // namespace fdem::material
