#include "io/toml_reader.h"

#include "core/error.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

namespace fdem::io
{

std::string location(const std::string& file, const toml::node* node)
{
  if (node && node->source().begin)
    return fmt::format("{}:{}:{}", file, node->source().begin.line, node->source().begin.column);
  return file;
}

std::string value_text(const toml::node* node)
{
  if (!node)
    return "(missing)";
  std::string s;
  auto scalar = [](const toml::node& n) -> std::string
  {
    if (auto f = n.as_floating_point())
      return fmt::format("{}", f->get());
    if (auto i = n.as_integer())
      return fmt::format("{}", i->get());
    if (auto b = n.as_boolean())
      return b->get() ? "true" : "false";
    if (auto str = n.as_string())
      return fmt::format("'{}'", str->get());
    std::ostringstream os;
    n.visit([&](auto&& v) { os << v; });
    return os.str();
  };
  if (auto a = node->as_array())
  {
    std::vector<std::string> items;
    for (const auto& e : *a)
      items.push_back(scalar(e));
    s = fmt::format("[{}]", fmt::join(items, ", "));
  }
  else
    s = scalar(*node);
  for (auto& c : s)
    if (c == '\n')
      c = ' ';
  if (s.size() > 60)
    s = s.substr(0, 57) + "...";
  return s;
}

toml::table parse_toml_file(const std::string& file)
{
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw InputError(ec ? fmt::format("{}: cannot access the file: {}", file, ec.message())
                        : fmt::format("{}: file does not exist", file));
  try
  {
    return toml::parse_file(file);
  }
  catch (const toml::parse_error& e)
  {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", file, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

TableReader::TableReader(const toml::table& table, std::string file, std::string path)
    : table_(&table), file_(std::move(file)), path_(std::move(path))
{
}

std::string TableReader::key_path(std::string_view key) const
{
  return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
}

void TableReader::fail(std::string_view key, std::string_view message) const
{
  const toml::node* n = table_->get(key);
  if (n)
    throw InputError(
        fmt::format("{}: {} = {}: {}", location(file_, n), key_path(key), value_text(n), message));
  throw InputError(fmt::format("{}: {}: {}", location(file_, table_), key_path(key), message));
}

void TableReader::fail_table(std::string_view message) const
{
  throw InputError(fmt::format("{}: {}: {}", location(file_, table_),
                               path_.empty() ? "(top level)" : path_, message));
}

bool TableReader::has(std::string_view key) const
{
  return table_->contains(key);
}

const toml::node* TableReader::node(std::string_view key) const
{
  read_.emplace(key);
  return table_->get(key);
}

void TableReader::accept(std::string_view key) const
{
  read_.emplace(key);
}

double TableReader::raw_number(std::string_view key) const
{
  const toml::node* n = node(key);
  if (!n)
    fail(key, "required key is missing");
  if (auto f = n->as_floating_point())
    return f->get();
  if (auto i = n->as_integer())
    return static_cast<double>(i->get());
  fail(key, "must be a number");
}

double TableReader::number(std::string_view key) const
{
  const double v = raw_number(key);
  if (!std::isfinite(v))
    fail(key, "must be a finite number");
  if (v != 0 && !std::isnormal(v))
    fail(key, fmt::format("is subnormal: must be 0 or a normal number (|x| >= {:g})",
                          std::numeric_limits<double>::min()));
  return v;
}

double TableReader::number(std::string_view key, double fallback) const
{
  return has(key) ? number(key) : (accept(key), fallback);
}

double TableReader::positive(std::string_view key) const
{
  const double v = raw_number(key);
  if (!std::isfinite(v))
    fail(key, "must be a finite number");
  if (!(v > 0))
    fail(key, "must be positive");
  if (!std::isnormal(v))
    fail(key, fmt::format("must be a positive normal number (at least {:g})",
                          std::numeric_limits<double>::min()));
  return v;
}

double TableReader::positive(std::string_view key, double fallback) const
{
  return has(key) ? positive(key) : (accept(key), fallback);
}

double TableReader::bounded(std::string_view key, double lo, double hi, std::string_view why) const
{
  const double v = number(key);
  if (!(v >= lo && v <= hi))
    fail(key, fmt::format("must lie in [{:g}, {:g}]{}{}", lo, hi, why.empty() ? "" : ": ", why));
  return v;
}

double TableReader::bounded(std::string_view key, double fallback, double lo, double hi,
                            std::string_view why) const
{
  return has(key) ? bounded(key, lo, hi, why) : (accept(key), fallback);
}

long TableReader::integer(std::string_view key, long fallback, long lo, long hi,
                          std::string_view why) const
{
  const long v = integer(key, fallback);
  if (v < lo || v > hi)
    fail(key, fmt::format("must lie in [{}, {}]{}{}", lo, hi, why.empty() ? "" : ": ", why));
  return v;
}

long TableReader::integer(std::string_view key, long fallback) const
{
  const toml::node* n = node(key);
  if (!n)
    return fallback;
  auto i = n->as_integer();
  if (!i)
    fail(key, "must be an integer");
  return static_cast<long>(i->get());
}

bool TableReader::boolean(std::string_view key, bool fallback) const
{
  const toml::node* n = node(key);
  if (!n)
    return fallback;
  auto b = n->as_boolean();
  if (!b)
    fail(key, "must be true or false");
  return b->get();
}

std::string TableReader::string(std::string_view key) const
{
  const toml::node* n = node(key);
  if (!n)
    fail(key, "required key is missing");
  auto s = n->as_string();
  if (!s)
    fail(key, "must be a string");
  return s->get();
}

std::string TableReader::string(std::string_view key, std::string fallback) const
{
  return has(key) ? string(key) : (accept(key), fallback);
}

std::vector<double> TableReader::numbers(std::string_view key, std::size_t length) const
{
  const toml::node* n = node(key);
  if (!n)
    fail(key, "required key is missing");
  auto a = n->as_array();
  if (!a)
    fail(key, "must be an array of numbers");
  std::vector<double> out;
  for (const auto& e : *a)
  {
    if (auto f = e.as_floating_point())
      out.push_back(f->get());
    else if (auto i = e.as_integer())
      out.push_back(static_cast<double>(i->get()));
    else
      fail(key, "must be an array of numbers");
    if (!std::isfinite(out.back()))
      fail(key, "must contain finite numbers only");
    if (out.back() != 0 && !std::isnormal(out.back()))
      fail(key, "must contain 0 or normal numbers only (no subnormal values)");
  }
  if (length > 0 && out.size() != length)
    fail(key, fmt::format("must have {} entries, has {}", length, out.size()));
  if (out.empty())
    fail(key, "must not be empty");
  return out;
}

std::vector<std::string> TableReader::strings(std::string_view key) const
{
  const toml::node* n = node(key);
  if (!n)
    fail(key, "required key is missing");
  std::vector<std::string> out;
  if (auto s = n->as_string())
    return {s->get()};
  auto a = n->as_array();
  if (!a)
    fail(key, "must be a string or an array of strings");
  for (const auto& e : *a)
  {
    auto s = e.as_string();
    if (!s)
      fail(key, "must be an array of strings");
    out.push_back(s->get());
  }
  return out;
}

TableReader TableReader::table(std::string_view key) const
{
  const toml::node* n = node(key);
  if (!n)
    fail(key, "required table is missing");
  auto t = n->as_table();
  if (!t)
    fail(key, "must be a table");
  return TableReader(*t, file_, key_path(key));
}

std::optional<TableReader> TableReader::optional_table(std::string_view key) const
{
  if (!has(key))
  {
    accept(key);
    return std::nullopt;
  }
  return table(key);
}

std::vector<TableReader> TableReader::tables(std::string_view key) const
{
  const toml::node* n = node(key);
  std::vector<TableReader> out;
  if (!n)
    return out;
  auto a = n->as_array();
  if (!a)
    fail(key, fmt::format("must be an array of tables ([[{}]])", key));
  for (std::size_t i = 0; i < a->size(); ++i)
  {
    auto t = (*a)[i].as_table();
    if (!t)
      fail(key, fmt::format("must be an array of tables ([[{}]])", key));
    out.emplace_back(*t, file_, fmt::format("{}[{}]", key_path(key), i));
  }
  return out;
}

std::vector<std::string> TableReader::keys() const
{
  std::vector<std::string> out;
  for (auto&& [k, v] : *table_)
  {
    out.emplace_back(k.str());
    read_.emplace(k.str());
  }
  return out;
}

void TableReader::finish() const
{
  for (auto&& [k, v] : *table_)
    if (!read_.contains(k.str()))
      throw InputError(fmt::format("{}: unknown key '{}'", location(file_, &v), key_path(k.str())));
}

} // namespace fdem::io
