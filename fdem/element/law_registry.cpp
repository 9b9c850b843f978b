#include "element/law_registry.h"

#include "core/error.h"
#include "element/law_set.h"
#include "material/hashin.h"
#include "material/hoffman_law.h"

#include <fmt/format.h>

namespace fdem::element
{

namespace
{
template <class Law> LawEntry law_entry()
{
  return {Law::name, &Law::read, &Law::problem,
          [](std::span<const Section> s,
             std::span<const material::PlyAxes2D> a) -> std::unique_ptr<PlaneStressLaw>
          { return std::make_unique<PlaneStressLawOf<Law>>(s, a); },
          [](std::span<const Section> s,
             std::span<const material::PlyAxes3D> a) -> std::unique_ptr<SolidLaw>
          { return std::make_unique<SolidLawOf<Law>>(s, a); }};
}

/// The laws: one line each.
const LawEntry laws[] = {
    law_entry<material::HoffmanLaw>(),
    law_entry<material::HashinLaw>(),
};
} // namespace

std::span<const LawEntry> registered_laws()
{
  return laws;
}

const LawEntry* find_law(std::string_view name)
{
  for (const auto& l : laws)
    if (name == l.name)
      return &l;
  return nullptr;
}

std::string law_names()
{
  std::string s;
  const auto n = std::size(laws);
  for (std::size_t i = 0; i < n; ++i)
    s += fmt::format("{}'{}'", i == 0 ? "" : i + 1 == n ? " or " : ", ", laws[i].name);
  return s;
}

std::string law_title(std::string_view name)
{
  std::string t(name);
  if (!t.empty() && t[0] >= 'a' && t[0] <= 'z')
    t[0] = static_cast<char>(t[0] - 'a' + 'A');
  return t;
}

const LawEntry& law_of(const Section& sec, const std::string& source)
{
  const LawEntry* law = find_law(sec.failure.law);
  if (!law)
    throw InputError(fmt::format("{}: part '{}': unknown failure model '{}' (known: {})", source,
                                 sec.name, sec.failure.law, law_names()));
  if (const auto why = law->problem(sec.failure); !why.empty())
    throw InputError(fmt::format("{}: part '{}': {}", source, sec.name, why));
  return *law;
}

const LawEntry* law_of_sections(std::span<const Section> sections, const std::string& source)
{
  const LawEntry* so_far = nullptr;
  const Section* first = nullptr;
  for (const auto& sec : sections)
  {
    if (!sec.failure.enabled)
      continue;
    const LawEntry& law = law_of(sec, source);
    if (so_far && so_far != &law)
      throw InputError(fmt::format(
          "{}: part '{}': failure model '{}', but part '{}' has '{}': the parts of a model "
          "share one intra-ply failure law",
          source, sec.name, law.name, first->name, so_far->name));
    if (!so_far)
      so_far = &law, first = &sec;
  }
  return so_far;
}

} // namespace fdem::element
