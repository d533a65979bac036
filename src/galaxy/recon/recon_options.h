#pragma once
// Recon's options, defined once: one table that `galaxyvdb recon`'s flags, a batch catalogue's keys and the batch's
// size estimate all read. Each entry has the flag's name (without dashes), the kind of value, the valid range or
// choices (checked by the catalogue when it is read; the library checks the values it is given, recon_limits.h
// holding the ranges the two share), the help text, the default as the help shows it, and what the value sets.
//
//   galaxy::ReconRequest r = galaxy::parseReconArgs({"--quality", "draft", "--pa", "-20", "--keep-stars"});
//   // r.recon.quality == Quality::Draft, *r.recon.preprocess.deproject.pa_deg == -20, !r.recon.preprocess.remove_stars
#include "galaxy/recon/recon.h"

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace galaxy {

/// A recon run as its command line describes it: the library's options and the two output choices of the CLI.
struct ReconRequest {
    ReconOptions recon;
    bool float_grids = false;   ///< --float-grids: galaxy.vdb's grids as 32-bit floats
    bool bake_emission = false; ///< --bake-emission: also the baked 'emission' grid
};

enum class OptionKind { Flag, Integer, Number, Text, Path, NumberList, Centre };

struct OptionSpec {
    std::string name; ///< the flag without its dashes ("map-res")
    OptionKind kind = OptionKind::Flag;
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    bool lo_open = false, hi_open = false;  ///< numbers: the range is inclusive unless these say otherwise
    std::vector<std::string> choices;       ///< texts: the allowed values (empty: any)
    bool even = false;                      ///< integers: must be even
    std::string help;
    std::string default_text;               ///< shown by --help (empty: none)
    /// Sets the request from the value's text (flags: "true"); throws InputError for text not of the kind.
    std::function<void(ReconRequest&, const std::string&)> set;
};

/// Every recon option a catalogue may set and the recon command parses from the table (all but the inputs, -o,
/// --threads, --force and --quiet).
const std::vector<OptionSpec>& reconOptionTable();
const OptionSpec* findReconOption(const std::string& name); ///< null when there is none

/// Applies "--name value" and "--flag" arguments in order (a catalogue's recon_args, or a test's). Throws InputError
/// naming the flag for an unknown flag, a missing value, or a value that is not of the flag's kind.
ReconRequest parseReconArgs(const std::vector<std::string>& args, ReconRequest base = {});

} // namespace galaxy
