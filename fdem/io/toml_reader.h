#pragma once
/// Strict reading of TOML tables: typed access with one-line error messages
/// that name the file, line, key and value, and refusal of unknown keys.

#include <toml++/toml.h>

#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace fdem::io
{

/// A view of one TOML table that remembers which keys were read.
/// Call finish() once all keys were read: any other key is an error.
class TableReader
{
public:
  TableReader(const toml::table& table, std::string file, std::string path);

  bool has(std::string_view key) const;

  /// Numbers are finite, and 0 or normal: a subnormal value (0 < |x| <
  /// 2.2e-308) is refused everywhere, it is never a meaningful input and
  /// its reciprocal overflows.
  double number(std::string_view key) const;                    ///< required
  double number(std::string_view key, double fallback) const;   ///< optional
  double positive(std::string_view key) const;                  ///< required, > 0 and normal
  double positive(std::string_view key, double fallback) const; ///< optional, > 0 and normal
  /// A number in [lo, hi]; `why` (the reason for the limits) is appended to
  /// the message "must lie in [lo, hi]".
  double bounded(std::string_view key, double lo, double hi, std::string_view why = {}) const;
  double bounded(std::string_view key, double fallback, double lo, double hi,
                 std::string_view why = {}) const;
  long integer(std::string_view key, long fallback) const;
  /// An integer in [lo, hi], range-checked as a 64-bit value before the
  /// caller narrows it (so that 4294967297 is refused, not read as 1).
  long integer(std::string_view key, long fallback, long lo, long hi,
               std::string_view why = {}) const;
  bool boolean(std::string_view key, bool fallback) const;
  std::string string(std::string_view key) const;
  std::string string(std::string_view key, std::string fallback) const;
  /// An array of numbers of the given length (0: any length >= 1).
  std::vector<double> numbers(std::string_view key, std::size_t length = 0) const;
  std::vector<std::string> strings(std::string_view key) const;
  /// A sub-table (required).
  TableReader table(std::string_view key) const;
  /// The sub-table if present.
  std::optional<TableReader> optional_table(std::string_view key) const;
  /// An array of tables (`[[key]]`); empty if absent.
  std::vector<TableReader> tables(std::string_view key) const;
  /// The keys of this table (marking them all as read).
  std::vector<std::string> keys() const;
  /// Mark a key as read without reading it (its value is handled elsewhere).
  void accept(std::string_view key) const;
  const toml::node* node(std::string_view key) const;

  /// Throw InputError for unknown keys.
  void finish() const;

  /// Throw InputError "file:line:col: path.key = value: message".
  [[noreturn]] void fail(std::string_view key, std::string_view message) const;
  /// Throw InputError "file:line:col: path: message" for the table itself.
  [[noreturn]] void fail_table(std::string_view message) const;

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string key_path(std::string_view key) const;

private:
  /// The value of a number key (integer or float), unchecked.
  double raw_number(std::string_view key) const;

  const toml::table* table_;
  std::string file_;
  std::string path_;
  mutable std::set<std::string, std::less<>> read_;
};

/// Parse a TOML file; a syntax error becomes an InputError with line and column.
toml::table parse_toml_file(const std::string& file);

/// "file:line:col" of a node (or just "file").
std::string location(const std::string& file, const toml::node* node);

/// The value of a node as TOML text (for error messages).
std::string value_text(const toml::node* node);

} // namespace fdem::io
