#pragma once
// The contact sheet of `galaxyvdb geometry IMG... -o DIR`: DIR/index.html, one card per image in the order given (its
// geometry figure, the inclination and PA with their uncertainties, the cue that decided, the notes; a failed image's
// error), for looking over a catalogue's geometry before reconstructing it.
//
//   std::vector<galaxy::GeometrySheetEntry> cards = ...; // one per image measured (or failed)
//   galaxy::writeFileAtomically(dir + "/index.html", galaxy::geometrySheetHtml(cards, images.size()));
#include "galaxy/recon/fit_json.h"

#include <cstddef>
#include <string>
#include <vector>

namespace galaxy {

struct GeometrySheetEntry {
    std::string input;                       ///< the image, as given
    std::string figure;                      ///< its figure's file name in the sheet's folder ("": none)
    std::string error;                       ///< not empty: the image failed, and why (deprojection unset)
    ReconReport::Deprojection deprojection;  ///< what was measured
    double max_inclination_deg = 75.0;       ///< recon refuses beyond this
    double seconds = 0.0;
};

/// The page: `entries` (those done, in order) out of `total` images. Every name from the user is escaped as HTML and,
/// in a link, percent-encoded (a file named "a #1?.png" or "<img onerror=...>.png" links to itself and runs nothing).
std::string geometrySheetHtml(const std::vector<GeometrySheetEntry>& entries, std::size_t total);

} // namespace galaxy
