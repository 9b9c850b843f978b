// Every bundled example runs as a regression test: it must finish, close its
// energy audit, and reproduce its reference numbers.
#include "driver/run.h"
#include "model/model_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using namespace fdem;

namespace
{
/// The column `name` of a CSV file.
std::vector<double> column(const std::filesystem::path& file, const std::string& name)
{
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  std::string h;
  int idx = -1, k = 0;
  while (std::getline(hs, h, ','))
  {
    if (h == name)
      idx = k;
    ++k;
  }
  EXPECT_GE(idx, 0) << name << " not in " << file;
  std::vector<double> out;
  while (std::getline(in, line))
  {
    std::stringstream ls(line);
    std::string v;
    for (int i = 0; i <= idx; ++i)
      std::getline(ls, v, ',');
    out.push_back(std::stod(v));
  }
  return out;
}
} // namespace

// The clamped four-ply beam under a 400 N triangular pulse: the paper's
// linear, uncracked analysis (kinematics = "small"). Reference values are
// from this code (a regression check, not a verification): the peak
// midpoint deflection. (With kinematics = "finite" the membrane stiffening
// of the clamped beam keeps the late peaks below the first, -0.2304 mm at
// 87.5 us.) Tolerance 0.5%:
// the run is deterministic; the margin only absorbs compiler and gmsh
// round-off in the mesh. The energy audit must close to 1e-4.
TEST(Examples, BeamImpact)
{
  const auto model = model::read_model(FDEM_SOURCE_DIR "/examples/beam_impact/beam.toml");
  driver::RunOptions opt;
  opt.out_dir = std::filesystem::path(FDEM_BUILD_DIR) / "example_runs" / "beam_impact";
  opt.quiet = true;
  opt.threads = 2;
  const auto sum = driver::run(model, opt);
  ASSERT_EQ(sum.status, "completed");
  EXPECT_LT(sum.final_energy_error, 1e-4);
  EXPECT_LT(sum.max_energy_error, 1e-4);
  const auto t = column(opt.out_dir / "history.csv", "time");
  const auto uy = column(opt.out_dir / "history.csv", "mid_top.uy");
  std::size_t ipk = 0;
  for (std::size_t i = 0; i < uy.size(); ++i)
    if (std::abs(uy[i]) > std::abs(uy[ipk]))
      ipk = i;
  std::printf("peak midpoint deflection %.6f mm at %.2f us\n", uy[ipk], t[ipk] * 1e6);
  EXPECT_NEAR(uy[ipk], -0.232398, 0.005 * 0.232398);
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir / "results.xdmf"));
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir / "results.h5"));
}
