#include "model/time_function.h"

#include <fmt/format.h>

#include <algorithm>

namespace fdem::model
{

TimeFunction::TimeFunction(std::string name, std::vector<double> t, std::vector<double> f)
    : name_(std::move(name)), t_(std::move(t)), f_(std::move(f))
{
}

double TimeFunction::operator()(double time) const
{
  if (t_.empty())
    return 1.0;
  if (time <= t_.front())
    return f_.front();
  if (time >= t_.back())
    return f_.back();
  const auto it = std::upper_bound(t_.begin(), t_.end(), time);
  const std::size_t i = static_cast<std::size_t>(it - t_.begin());
  const double w = (time - t_[i - 1]) / (t_[i] - t_[i - 1]);
  return (1 - w) * f_[i - 1] + w * f_[i];
}

TimeFunction parse_time_function(const io::TableReader& t, const std::string& name)
{
  auto times = t.numbers("t");
  auto values = t.numbers("f");
  if (times.size() != values.size())
    t.fail("f", fmt::format("must have as many entries as t ({})", times.size()));
  for (std::size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1]))
      t.fail("t", "times must be strictly increasing");
  t.finish();
  return TimeFunction(name, std::move(times), std::move(values));
}

} // namespace fdem::model
