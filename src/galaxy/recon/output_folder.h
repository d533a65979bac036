#pragma once
// The reconstruction's output folder: galaxy.vdb, the EXR maps, fit.json (fit_json.h) and report.html with its PNG
// figures (report_html.h), written into a temporary sibling folder that replaces the old one only when complete.
//
//   galaxy::ReconResult r = galaxy::reconstruct(opt);
//   galaxy::writeReconOutputs("out/m81", r);                          // refuses a folder recon did not write
//   galaxy::writeReconOutputs("out/m81", r, display, &cancel, /*force=*/true);
#include "galaxy/recon/recon.h"

#include <atomic>
#include <string>

namespace galaxy {

/// Writes dir/galaxy.vdb, the EXR maps (deprojected, render_initial, render_final, residual, render_60, observed,
/// dust_map, star_map, perspective, closeup), fit.json and report.html with its PNG figures. Everything is written
/// into a temporary sibling folder that replaces `dir` only when complete; on failure `dir` is left as it was.
/// `dir` is replaced only when it is missing, empty or written by galaxyvdb recon (galaxy/core/atomic_dir.h); any
/// other folder is refused with an IoError naming it, before anything is written, unless `force`.
/// `cancel`, when set during the write, stops it (Cancelled) and removes the temporary folder.
void writeReconOutputs(const std::string& dir, const ReconResult& r, const DisplayOptions& display = {},
                       const std::atomic<bool>* cancel = nullptr, bool force = false);

} // namespace galaxy
