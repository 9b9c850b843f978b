#include "material/material_library.h"

#include "core/error.h"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <vector>

#if !defined(FDEM_INSTALL_DATA_DIR) || !defined(FDEM_INSTALL_DATA_SUBDIR)
#error "FDEM_INSTALL_DATA_DIR and FDEM_INSTALL_DATA_SUBDIR must be defined by the build"
#endif
#ifndef FDEM_DATA_DIR
#error "FDEM_DATA_DIR must be defined by the build"
#endif

namespace fdem::material
{

namespace
{
/// A positive number under `key` within [lo, hi], else an InputError "a
/// <what> must lie in [lo, hi] <unit>".
double positive_within(const io::TableReader& t, std::string_view key, double lo, double hi,
                       std::string_view what, std::string_view unit)
{
  const double v = t.positive(key);
  if (v < lo || v > hi)
    t.fail(key, fmt::format("a {} must lie in [{:g}, {:g}] {}", what, lo, hi, unit));
  return v;
}
} // namespace

double read_strength(const io::TableReader& t, std::string_view key)
{
  return positive_within(t, key, min_strength, max_strength, "strength", "MPa (1 kPa to 1 TPa)");
}

double read_strength(const io::TableReader& t, std::string_view key, double fallback)
{
  return t.has(key) ? read_strength(t, key) : (t.accept(key), fallback);
}

double read_fracture_energy(const io::TableReader& t, std::string_view key)
{
  return positive_within(t, key, min_fracture_energy, max_fracture_energy, "fracture energy",
                         "N/mm");
}

double read_angle(const io::TableReader& t, std::string_view key, double fallback)
{
  return t.bounded(key, fallback, -max_angle, max_angle, "a fibre angle in degrees");
}

ElasticMaterial parse_material(const io::TableReader& t, const std::string& name)
{
  ElasticMaterial m;
  m.name = name;
  m.source = t.string("source", "");
  const std::string type = t.string("type");
  m.rho = t.positive("rho");
  if (type == "isotropic")
  {
    const double E = t.positive("E");
    const double nu = t.number("nu");
    if (!(nu > -1.0 && nu < 0.5))
      t.fail("nu", "Poisson's ratio of an isotropic material must lie in (-1, 0.5)");
    m.E1 = m.E2 = m.E3 = E;
    m.nu12 = m.nu13 = m.nu23 = nu;
    m.G12 = m.G13 = m.G23 = E / (2 * (1 + nu));
  }
  else if (type == "orthotropic")
  {
    m.orthotropic = true;
    m.E1 = t.positive("E11");
    m.E2 = t.positive("E22");
    m.G12 = t.positive("G12");
    m.nu12 = t.number("nu12");
    // Transversely isotropic defaults for the out-of-plane constants.
    m.E3 = t.positive("E33", m.E2);
    m.G13 = t.positive("G13", m.G12);
    m.nu13 = t.number("nu13", m.nu12);
    m.nu23 = t.number("nu23", m.nu12);
    m.G23 = t.positive("G23", m.E2 / (2 * (1 + m.nu23)));
    const double nu21 = m.nu12 * m.E2 / m.E1;
    if (!(1 - m.nu12 * nu21 > 0))
      t.fail("nu12", fmt::format("stiffness is not positive definite: nu12^2 must be below "
                                 "E11/E22 = {:g}",
                                 m.E1 / m.E2));
    if (auto why = positive_definiteness_problem(m); !why.empty())
      t.fail_table(fmt::format("material '{}': stiffness is not positive definite: {}", name, why));
  }
  else
    t.fail("type", "must be \"isotropic\" or \"orthotropic\"");

  if (auto s = t.optional_table("strength"))
  {
    auto& st = m.strength;
    st.Xt = read_strength(*s, "Xt", 0);
    st.Xc = read_strength(*s, "Xc", 0);
    st.Yt = read_strength(*s, "Yt", 0);
    st.Yc = read_strength(*s, "Yc", 0);
    st.Zt = read_strength(*s, "Zt", st.Yt);
    st.Zc = read_strength(*s, "Zc", st.Yc);
    st.S12 = read_strength(*s, "S12", 0);
    st.S13 = read_strength(*s, "S13", st.S12);
    st.S23 = read_strength(*s, "S23", 0);
    s->finish();
  }
  t.finish();
  return m;
}

MaterialLibrary read_material_library(const std::filesystem::path& file)
{
  const std::string f = file.string();
  const toml::table root = io::parse_toml_file(f);
  io::TableReader top(root, f, "");
  MaterialLibrary lib;
  for (const auto& name : top.keys())
  {
    lib.emplace(name, parse_material(top.table(name), name));
  }
  return lib;
}

std::filesystem::path default_library_path()
{
  if (const char* env = std::getenv("FDEM_MATERIAL_LIBRARY"))
    return env;
  // An installed program reads the library installed with it (PREFIX/bin/fdem:
  // PREFIX/share/fdem/materials.toml, wherever the tree was moved); a
  // program of the build tree, or one linking the library, the source
  // tree's, then the one installed at the configured prefix.
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  std::vector<std::filesystem::path> candidates;
  if (!ec)
    candidates.push_back(exe.parent_path().parent_path() / FDEM_INSTALL_DATA_SUBDIR /
                         "materials.toml");
  candidates.push_back(std::filesystem::path(FDEM_DATA_DIR) / "materials.toml");
  candidates.push_back(std::filesystem::path(FDEM_INSTALL_DATA_DIR) / "materials.toml");
  for (const auto& c : candidates)
    if (std::filesystem::is_regular_file(c, ec))
      return c;
  return candidates[candidates.size() - 2]; // the source tree's: named in the error
}

MaterialLibrary read_file_materials(const io::TableReader& top, const std::filesystem::path& dir)
{
  std::filesystem::path path = default_library_path();
  if (top.has("material_library"))
  {
    const std::filesystem::path q(top.string("material_library"));
    path = q.is_absolute() ? q : dir / q;
  }
  MaterialLibrary lib;
  try
  {
    lib = read_material_library(path);
  }
  catch (const InputError& e)
  {
    if (!top.has("material_library"))
      throw;
    // Name the key that points at the broken library.
    top.fail("material_library", fmt::format("cannot read it: {}", e.what()));
  }
  if (auto mats = top.optional_table("materials"))
    for (const auto& name : mats->keys())
      lib[name] = parse_material(mats->table(name), name);
  return lib;
}

} // namespace fdem::material
