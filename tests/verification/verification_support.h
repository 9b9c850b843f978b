#pragma once
/// Helpers shared by the verification tests: a scratch directory per test,
/// the structured strip mesh of tests/data/verification/strip.geo with the
/// test's parameters, and small numerical utilities (crossings, rates).

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdem::verification
{

/// A fresh, empty directory for one test's model files. It is removed by
/// the destructor unless the test failed (then it is kept for inspection).
class ScratchDir
{
public:
  explicit ScratchDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              fmt::format("fdem_verification_{}_{}", name, static_cast<long>(::getpid())))
  {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir()
  {
    std::error_code ec;
    if (!::testing::Test::HasFailure())
      std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& file) const { return path_ / file; }

private:
  std::filesystem::path path_;
};

inline void write_text(const std::filesystem::path& file, const std::string& text)
{
  std::ofstream out(file);
  out << text;
  if (!out)
    throw std::runtime_error("cannot write " + file.string());
}

/// Parameters of tests/data/verification/strip.geo: the rectangle
/// [0, L] x [y0, y0 + H] in nx x ny rectangles, two triangles each.
struct StripMesh
{
  double L = 100, H = 1, y0 = 0;
  int nx = 100, ny = 1;
  bool alternate = false; ///< alternating diagonals (else all the same way)
};

/// Write `dir/file` as a .geo that sets the parameters and includes the
/// strip geometry of the test data folder.
inline void write_strip_geo(const std::filesystem::path& file, const StripMesh& m)
{
  const auto geo = std::filesystem::path(FDEM_TEST_DATA_DIR) / "verification" / "strip.geo";
  write_text(file, fmt::format("L = {:.17g}; H = {:.17g}; y0 = {:.17g}; nx = {}; ny = {}; "
                               "diagonals = {};\nInclude \"{}\";\n",
                               m.L, m.H, m.y0, m.nx, m.ny, m.alternate ? 1 : 0, geo.string()));
}

/// Times at which the sampled signal s(t) crosses `level`, by linear
/// interpolation between samples. `direction` > 0: upward crossings only,
/// < 0: downward only, 0: both.
inline std::vector<double> crossings(const std::vector<double>& t, const std::vector<double>& s,
                                     double level, int direction = 0)
{
  std::vector<double> out;
  for (std::size_t i = 1; i < t.size(); ++i)
  {
    const double a = s[i - 1] - level, b = s[i] - level;
    const bool up = a < 0 && b >= 0, down = a > 0 && b <= 0;
    if ((up && direction >= 0) || (down && direction <= 0))
      out.push_back(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
  }
  return out;
}

/// Observed order of convergence between two errors at mesh sizes h1 > h2.
inline double observed_rate(double e_coarse, double e_fine, double h_coarse, double h_fine)
{
  return std::log(e_coarse / e_fine) / std::log(h_coarse / h_fine);
}

} // namespace fdem::verification
