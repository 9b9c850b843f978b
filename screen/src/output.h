#pragma once
/// The screen's files besides the XDMF/HDF5 fields: the region file the
/// coupling stage reads (region.json, docs/screen.md), the text summary
/// and the load-step history (CSV).

#include "case_file.h"
#include "result.h"

#include <filesystem>
#include <string>

namespace fdem::screen
{

/// The one-paragraph summary: marked volume fraction, the peak indices and
/// where they are, the critical plies and interfaces.
std::string summary_text(const Case& c, const ScreenResult& r);

/// region.json as text.
std::string region_json(const Case& c, const ScreenResult& r, double cell_size);

/// The history of the load steps as CSV text.
std::string history_csv(const ScreenResult& r);

/// Write region.json, summary.txt and screen_history.csv into dir, each
/// atomically.
void write_region_files(const std::filesystem::path& dir, const Case& c, const ScreenResult& r,
                        double cell_size);

} // namespace fdem::screen
