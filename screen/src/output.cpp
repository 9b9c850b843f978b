#include "output.h"

#include "core/version.h"
#include "io/atomic_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace fdem::screen
{
namespace
{
nlohmann::json part_json(const RegionPart& p, double threshold)
{
  nlohmann::json j;
  j["index"] = p.index;
  j["critical"] = p.peak >= threshold;
  j["peak_index"] = p.peak;
  j["peak_at"] = p.where;
  j["seed_cells"] = p.seeds;
  j["marked_cells"] = p.marked;
  j["marked_volume"] = p.marked_volume;
  nlohmann::json boxes = nlohmann::json::array();
  for (const auto& b : p.boxes)
    boxes.push_back({{"x0", b.x0}, {"y0", b.y0}, {"x1", b.x1}, {"y1", b.y1}, {"cells", b.cells}});
  j["boxes"] = boxes;
  nlohmann::json cells = nlohmann::json::array();
  for (const auto& c : p.cells)
    cells.push_back({c.x, c.y});
  j["cells"] = cells;
  return j;
}
} // namespace

std::string summary_text(const Case& c, const ScreenResult& r)
{
  const auto& s = c.screen;
  std::string crit_plies, crit_ifs;
  for (const auto& p : r.plies)
    if (p.marked > 0)
      crit_plies += fmt::format("{}{} ({:g} deg)", crit_plies.empty() ? "" : ", ", p.index + 1,
                                c.plies[static_cast<std::size_t>(p.index)].angle);
  for (const auto& p : r.interfaces)
    if (p.seeds > 0)
      crit_ifs += fmt::format("{}{}/{}", crit_ifs.empty() ? "" : ", ", p.index + 1, p.index + 2);
  const RegionPart* top_ply = nullptr;
  for (const auto& p : r.plies)
    if (!top_ply || p.peak > top_ply->peak)
      top_ply = &p;
  const RegionPart* top_if = nullptr;
  for (const auto& p : r.interfaces)
    if (!top_if || p.peak > top_if->peak)
      top_if = &p;
  std::string text = fmt::format("Screen of {} ({} plies, {} cells, {} rank(s), {:.2f} s): under "
                                 "the load envelope the largest Hoffman index is "
                                 "{:.3g}",
                                 c.title.empty() ? c.file.filename().string() : c.title,
                                 c.plies.size(), r.cells, r.ranks, r.wall_time, r.peak_hoffman);
  if (top_ply)
    text += fmt::format(" (ply {} at x = {:.3g}, y = {:.3g}, z = {:.3g} mm)", top_ply->index + 1,
                        top_ply->where[0], top_ply->where[1], top_ply->where[2]);
  if (top_if)
    text += fmt::format(
        ", the largest interlaminar (Chang-Springer) index {:.3g} (interface {}/{} at x = {:.3g}, "
        "y = {:.3g} mm)",
        top_if->peak, top_if->index + 1, top_if->index + 2, top_if->where[0], top_if->where[1]);
  text += fmt::format(
      " and the largest von Mises index {:.3g}. With threshold {:g} and margin {:g} mm, {} of {} "
      "cells are marked, {:.2f}% of the volume",
      r.peak_von_mises, s.threshold, s.margin, r.cells_marked, r.cells,
      100.0 * r.marked_volume / r.volume);
  text +=
      crit_plies.empty() ? "; no ply is critical" : fmt::format("; marked plies: {}", crit_plies);
  text += crit_ifs.empty() ? "; no interface is critical."
                           : fmt::format("; critical interfaces: {}.", crit_ifs);
  return text;
}

std::string region_json(const Case& c, const ScreenResult& r, double cell_size)
{
  nlohmann::json j;
  j["format"] = "fdem-screen region 1";
  j["fdem_version"] = fdem::version;
  j["case"] = c.file.string();
  j["structure"] = c.structure == Structure::plate ? "plate" : "beam";
  j["extent"] = {c.length, c.structure == Structure::plate ? c.width : 0.0, c.thickness};
  nlohmann::json ms = nlohmann::json::array();
  for (auto m : c.screen.measures)
    ms.push_back(to_string(m));
  j["measures"] = ms;
  j["threshold"] = c.screen.threshold;
  j["margin"] = c.screen.margin;
  j["cell_size"] = cell_size;
  j["marked_volume_fraction"] = r.marked_volume / r.volume;
  nlohmann::json plies = nlohmann::json::array();
  for (const auto& p : r.plies)
  {
    auto pj = part_json(p, c.screen.threshold);
    const auto& ply = c.plies[static_cast<std::size_t>(p.index)];
    pj["angle"] = ply.angle;
    pj["material"] = ply.material;
    pj["z"] = {ply.z0, ply.z1};
    pj["critical"] = p.seeds > 0;
    plies.push_back(pj);
  }
  j["plies"] = plies;
  nlohmann::json ifs = nlohmann::json::array();
  for (const auto& p : r.interfaces)
  {
    auto pj = part_json(p, c.screen.threshold);
    pj["between"] = {p.index, p.index + 1};
    pj["z"] = c.plies[static_cast<std::size_t>(p.index)].z1;
    pj["critical"] = p.seeds > 0;
    ifs.push_back(pj);
  }
  j["interfaces"] = ifs;
  return j.dump(1) + "\n";
}

std::string history_csv(const ScreenResult& r)
{
  std::string s =
      "step,time,load_factor,newton_iterations,residual,peak_ply_index,peak_interlaminar_index,"
      "plastic_volume,external_work,kinetic_energy";
  const std::size_t np = r.steps.empty() ? 0 : r.steps.front().probe_u.size();
  for (std::size_t k = 0; k < np; ++k)
    s += fmt::format(",probe{0}_ux,probe{0}_uy,probe{0}_uz", k + 1);
  s += "\n";
  for (std::size_t i = 0; i < r.steps.size(); ++i)
  {
    const auto& st = r.steps[i];
    s += fmt::format("{},{:.9g},{:.9g},{},{:.6e},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}", i + 1,
                     st.time, st.factor, st.iterations, st.residual, st.peak_ply_index,
                     st.peak_interlaminar, st.plastic_volume, st.external_work, st.kinetic_energy);
    for (const auto& u : st.probe_u)
      s += fmt::format(",{:.9e},{:.9e},{:.9e}", u[0], u[1], u[2]);
    s += "\n";
  }
  return s;
}

void write_region_files(const std::filesystem::path& dir, const Case& c, const ScreenResult& r,
                        double cell_size)
{
  io::write_file_atomic(dir / "region.json", region_json(c, r, cell_size));
  io::write_file_atomic(dir / "summary.txt", r.summary + "\n");
  io::write_file_atomic(dir / "screen_history.csv", history_csv(r));
}

} // namespace fdem::screen
