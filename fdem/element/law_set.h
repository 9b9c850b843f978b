#pragma once
/// A material law as the element sets hold it: the per-section data of one
/// law (material/law.h) and its kernels, behind one virtual interface per
/// dimension. An element set calls it once per block of elements (the
/// kernel: a function pointer chosen once per force evaluation) and once
/// per operation on the whole state, never per point. The implementations
/// are the templates below, instantiated per law by law_entry<Law>() in
/// element/law_registry.cpp.

#include "element/material_state.h"
#include "element/section.h"
#include "element/solid3d_kernel.h"
#include "element/tri3_kernel.h"
#include "material/law.h"
#include "mesh/mesh.h"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem::element
{

/// What every law of an element set offers besides its kernels.
class FailureLaw
{
public:
  virtual ~FailureLaw() = default;
  virtual const char* name() const = 0;
  /// The law's doubles per point (MaterialState::nhistory).
  virtual int history() const = 0;
  /// L::Data per section, for the kernels' law context.
  virtual const void* data() const = 0;
  /// out[p] = the softening fraction of point p (section section[p]).
  virtual void softening(const MaterialState& st, std::span<const std::int32_t> section,
                         std::span<double> out) const = 0;
  /// The points listed, their history copied from their parents, made
  /// right for their band widths (lc: 2 per listed point).
  virtual void rebanded(MaterialState& st, std::span<const std::int64_t> points,
                        std::span<const std::int32_t> section,
                        std::span<const double> lc) const = 0;
};

/// One law's sections of a 2D element set.
class PlaneStressLaw : public FailureLaw
{
public:
  using Kernel = double (*)(std::int32_t, std::int32_t, const std::int32_t*, const double*,
                            const std::int32_t*, const double*, const double*, double*,
                            const tri3::LawContext&, LawTally&);
  virtual Kernel kernel(bool energy, bool finite) const = 0;
};

/// One law's sections of a 3D element set.
class SolidLaw : public FailureLaw
{
public:
  using Kernel = double (*)(std::int32_t, std::int32_t, const std::int32_t*, const double*,
                            const std::int32_t*, const double*, const double*, double*,
                            const solid::LawContext*, LawTally*);
  virtual Kernel kernel(mesh::CellType type, bool finite, bool energy) const = 0;
};

/// The FailureLaw part of law Law's dimension L (its PlaneStress or Solid)
/// over the interface Base.
template <class Law, class L, class Base> class LawOf : public Base
{
public:
  template <class Axes>
  LawOf(std::span<const Section> sections, std::span<const Axes> axes) : data_(sections.size())
  {
    // The per-section data for the sections with a failure model (the
    // others default).
    for (std::size_t k = 0; k < sections.size(); ++k)
      if (axes[k].enabled)
        data_[k] = L::make(sections[k].failure, axes[k]);
  }
  const char* name() const override { return Law::name; }
  int history() const override { return L::history; }
  const void* data() const override { return data_.data(); }
  void softening(const MaterialState& st, std::span<const std::int32_t> section,
                 std::span<double> out) const override
  {
    for (std::size_t p = 0; p < out.size(); ++p)
      out[p] = L::softening(data_[section[p]], st.history_of(p));
  }
  void rebanded(MaterialState& st, std::span<const std::int64_t> points,
                std::span<const std::int32_t> section, std::span<const double> lc) const override
  {
    for (std::size_t i = 0; i < points.size(); ++i)
    {
      const auto p = static_cast<std::size_t>(points[i]);
      L::rebanded(data_[section[i]], &lc[2 * i], st.mode[p], st.history_of(p));
    }
  }

private:
  std::vector<typename L::Data> data_;
};

template <class Law>
class PlaneStressLawOf final : public LawOf<Law, typename Law::PlaneStress, PlaneStressLaw>
{
  using L = typename Law::PlaneStress;
  using Kernel = PlaneStressLaw::Kernel;

public:
  using LawOf<Law, L, PlaneStressLaw>::LawOf;
  Kernel kernel(bool energy, bool finite) const override
  {
    static constexpr Kernel k[4] = {
        tri3::law_forces<L, false, false>, tri3::law_forces<L, false, true>,
        tri3::law_forces<L, true, false>, tri3::law_forces<L, true, true>};
    return k[(energy ? 2 : 0) + (finite ? 1 : 0)];
  }
};

template <class Law> class SolidLawOf final : public LawOf<Law, typename Law::Solid, SolidLaw>
{
  using L = typename Law::Solid;
  using Kernel = SolidLaw::Kernel;
  template <int NPC, int NGP> static Kernel pick(bool finite, bool energy)
  {
    if (finite)
      return energy ? solid::solid_forces<NPC, NGP, true, true, L>
                    : solid::solid_forces<NPC, NGP, true, false, L>;
    return energy ? solid::solid_forces<NPC, NGP, false, true, L>
                  : solid::solid_forces<NPC, NGP, false, false, L>;
  }

public:
  using LawOf<Law, L, SolidLaw>::LawOf;
  Kernel kernel(mesh::CellType type, bool finite, bool energy) const override
  {
    switch (type)
    {
    case mesh::CellType::tetrahedron4:
      return pick<4, 1>(finite, energy);
    case mesh::CellType::wedge6:
      return pick<6, 2>(finite, energy);
    default:
      return pick<8, 8>(finite, energy);
    }
  }
};

} // namespace fdem::element
