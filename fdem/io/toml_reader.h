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

  double number(std::string_view key) const;                    ///< required
  double number(std::string_view key, double fallback) const;   ///< optional
  double positive(std::string_view key) const;                  ///< required, > 0
  double positive(std::string_view key, double fallback) const; ///< optional, > 0
  long integer(std::string_view key, long fallback) const;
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
