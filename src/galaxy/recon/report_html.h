#pragma once
// report.html, the page of a reconstruction's folder, and its PNG figures, in the manner of the paper's Figs. 6 and
// 8: the measured geometry, the face-on fit and its difference, the dust map, the observed view, the oblique checks,
// the previews, the convergence plot and a table of the numbers (read from fit.json's ReconReport).
//
//   galaxy::ReconReport rep = r.report;
//   rep.vdb_file_bytes = 18'800'000;                   // the page shows galaxy.vdb's size
//   galaxy::writeReportHtml("out/m81.tmp", r, [&]() -> const galaxy::ReconReport& { return rep; }, {});
//                                                      // input.png, render.png, ..., dust.png, report.html
#include "galaxy/recon/recon.h"

#include <functional>
#include <string>

namespace galaxy {

/// Writes the PNG figures and report.html into the existing folder `dir` (writeReconOutputs' temporary one, which
/// also holds the files the page links to: galaxy.vdb, fit.json, the EXR maps). The images come from `r`, the numbers
/// from `report()`, called once after the figures (writeReconOutputs finishes galaxy.vdb meanwhile); `display` sets
/// the figures' display transform and exposure. `betweenFiles` is called before each file (writeReconOutputs stops
/// there when cancelled).
void writeReportHtml(const std::string& dir, const ReconResult& r, const std::function<const ReconReport&()>& report,
                     const DisplayOptions& display, const std::function<void()>& betweenFiles = {});

} // namespace galaxy
