// The guards of io::TableReader: non-finite and subnormal numbers, bounded
// numbers and range-checked integers (the mutation sweep of tests/fuzz).

#include "core/error.h"
#include "io/toml_reader.h"

#include <gtest/gtest.h>

#include <string>

using fdem::InputError;
using fdem::io::TableReader;

namespace
{

/// The message of the InputError that f throws ("" if none).
template <class F> std::string error_of(F&& f)
{
  try
  {
    f();
  }
  catch (const InputError& e)
  {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part)
{
  return s.find(part) != std::string::npos;
}

} // namespace

TEST(TomlReader, NumbersAreFiniteAndNormal)
{
  const auto root = toml::parse("a = 1e-320\nb = nan\nc = inf\nd = 0.0\ne = -2.5e-300\n");
  const TableReader t(root, "m.toml", "");
  EXPECT_TRUE(contains(error_of([&] { t.number("a"); }), "m.toml:1:5: a = "));
  EXPECT_TRUE(contains(error_of([&] { t.number("a"); }), "is subnormal"));
  EXPECT_TRUE(contains(error_of([&] { t.number("b"); }), "must be a finite number"));
  EXPECT_TRUE(contains(error_of([&] { t.number("c"); }), "must be a finite number"));
  EXPECT_EQ(t.number("d"), 0.0);
  EXPECT_EQ(t.number("e"), -2.5e-300); // small but normal
}

TEST(TomlReader, PositiveWantsAPositiveNormalNumber)
{
  const auto root = toml::parse("a = 1e-320\nb = 0\nc = -1\nd = inf\ne = 2.3e-308\n");
  const TableReader t(root, "m.toml", "");
  EXPECT_TRUE(contains(error_of([&] { t.positive("a"); }), "must be a positive normal number"));
  EXPECT_TRUE(contains(error_of([&] { t.positive("b"); }), "must be positive"));
  EXPECT_TRUE(contains(error_of([&] { t.positive("c"); }), "must be positive"));
  EXPECT_TRUE(contains(error_of([&] { t.positive("d"); }), "must be a finite number"));
  EXPECT_EQ(t.positive("e"), 2.3e-308);
  EXPECT_EQ(t.positive("missing", 3.0), 3.0);
}

TEST(TomlReader, BoundedNumbersPrintTheirLimits)
{
  const auto root = toml::parse("a = 11.0\nb = 10\n");
  const TableReader t(root, "m.toml", "");
  const std::string why = error_of([&] { t.bounded("a", 0.0, 10.0, "the reason"); });
  EXPECT_TRUE(contains(why, "a = 11: must lie in [0, 10]: the reason")) << why;
  EXPECT_EQ(t.bounded("b", 0.0, 10.0), 10.0);
  EXPECT_EQ(t.bounded("missing", 5.0, 0.0, 10.0), 5.0);
}

TEST(TomlReader, IntegersAreRangeCheckedBeforeTheyAreNarrowed)
{
  // 2^32 + 1 and 2^32 + 2: as an int they would be 1 and 2.
  const auto root = toml::parse("a = 4294967297\nb = 4294967298\nc = 7\nd = 1.5\n");
  const TableReader t(root, "m.toml", "");
  EXPECT_TRUE(
      contains(error_of([&] { t.integer("a", 1, 1, 64); }), "a = 4294967297: must lie in [1, 64]"));
  EXPECT_TRUE(contains(error_of([&] { t.integer("b", 4, 1, 10000); }), "must lie in [1, 10000]"));
  EXPECT_EQ(t.integer("c", 4, 1, 10), 7);
  EXPECT_EQ(t.integer("missing", 4, 1, 10), 4);
  EXPECT_TRUE(contains(error_of([&] { t.integer("d", 4, 1, 10); }), "must be an integer"));
}

TEST(TomlReader, ArraysRefuseSubnormalAndNonFiniteEntries)
{
  const auto root = toml::parse("a = [1.0, 1e-320]\nb = [0.0, nan]\nc = [0.0, 1.0]\n");
  const TableReader t(root, "m.toml", "");
  EXPECT_TRUE(contains(error_of([&] { t.numbers("a"); }), "no subnormal values"));
  EXPECT_TRUE(contains(error_of([&] { t.numbers("b"); }), "finite numbers only"));
  EXPECT_EQ(t.numbers("c", 2).size(), 2u);
}
