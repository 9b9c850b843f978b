#pragma once
/// Piecewise-linear time functions (load and boundary-condition histories).

#include "io/toml_reader.h"

#include <string>
#include <vector>

namespace fdem::model
{

/// f(t) by linear interpolation in a table of strictly increasing times;
/// the first value before the table, the last one after it. An empty table
/// is the constant 1.
class TimeFunction
{
public:
  TimeFunction() = default;
  TimeFunction(std::string name, std::vector<double> t, std::vector<double> f);

  double operator()(double time) const;
  const std::string& name() const { return name_; }
  const std::vector<double>& times() const { return t_; }
  const std::vector<double>& values() const { return f_; }

private:
  std::string name_ = "constant";
  std::vector<double> t_, f_;
};

/// A function table {t = [...], f = [...]} (docs/model-file.md): as many
/// values as times, times strictly increasing.
TimeFunction parse_time_function(const io::TableReader& t, const std::string& name);

} // namespace fdem::model
