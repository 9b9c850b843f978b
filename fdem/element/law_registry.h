#pragma once
/// The registry of material laws, keyed by the model file's name
/// (`[parts.failure] model = "hoffman"`): per law the reader of its keys,
/// its validator and the factories of its per-section data and kernels
/// for the 2D and 3D element sets. Adding a law is its own file
/// (material/law.h says what it provides) and one line in
/// law_registry.cpp (docs/design.md, "Material laws").

#include "element/section.h"
#include "io/toml_reader.h"
#include "material/law.h"

#include <memory>
#include <span>
#include <string>
#include <string_view>

namespace fdem::element
{

class PlaneStressLaw;
class SolidLaw;

struct LawEntry
{
  const char* name;
  /// Reads the law's keys of a [parts.failure] table into sf (InputError
  /// naming file:line, key and value).
  void (*read)(const io::TableReader& f, SectionFailure& sf);
  /// Empty, or why the law refuses sf.
  std::string (*problem)(const SectionFailure& sf);
  std::unique_ptr<PlaneStressLaw> (*plane_stress)(std::span<const Section> sections,
                                                  std::span<const material::PlyAxes2D> axes);
  std::unique_ptr<SolidLaw> (*solid)(std::span<const Section> sections,
                                     std::span<const material::PlyAxes3D> axes);
};

/// Every registered law, in registration order.
std::span<const LawEntry> registered_laws();
/// The law called name, or null.
const LawEntry* find_law(std::string_view name);
/// "'hoffman' or 'hashin'": the names for a message.
std::string law_names();

/// The name for a message: "Hoffman" for "hoffman".
std::string law_title(std::string_view name);

/// The law of section sec (its failure model enabled): InputError
/// "source: part 'name': why" when it is unknown or refuses the section.
const LawEntry& law_of(const Section& sec, const std::string& source);

/// The failure law of an element set's sections: law_of each section whose
/// failure model is enabled, one law for all of them (else InputError
/// naming two parts of different laws); null when no section has one.
const LawEntry* law_of_sections(std::span<const Section> sections, const std::string& source);

} // namespace fdem::element
