#pragma once
// A catalogue of galaxies for `galaxyvdb batch` (TOML, read through toml++):
//
//   [defaults]                      # recon options under the recon CLI's flag names without dashes
//   quality = "draft"
//   map-res = 32
//   [defaults.renders]              # the renders wanted for every galaxy (all optional)
//   stills = [0, 60]                # inclinations (degrees): DIR/NAME/stills/still_060.{exr,png}
//   still-size = 256
//   flyby = "orbit"                 # a fly-by preset, with
//   frames = 48                     #   this many frames into DIR/NAME/flyby/
//   flyby-size = [320, 180]         #   perspective frames of this size, or
//   dome = 512                      #   domemaster (fisheye) frames of dome x dome instead
//   chunk = 12                      #   frames per Slurm task
//
//   [[galaxy]]
//   name = "m81"                    # the folder DIR/m81/
//   visible = "data/m81.png"        # paths relative to this file
//   stars = "data/m81_irac1.fits"   # optional; dust = ["a.fits", "b.fits"] optional
//   inclination = 58                # geometry overrides and any recon option
//   [galaxy.renders]                # this galaxy's renders: [defaults.renders] with these keys replaced
//   flyby = "dome-tour"             #   ("none": no fly-by for it; stills = []: no stills)
//
// Every problem (a TOML syntax error, an unknown key, a missing file, a duplicate name, a bad value) is found
// before any work starts; loadCatalog reports them all at once in one InputError, one line each, naming the
// galaxy and the key.
#include "galaxy/recon/recon_options.h"

#include <cstdint>
#include <string>
#include <vector>

namespace galaxy {

/// The renders made for every galaxy after its reconstruction.
struct RenderPlan {
    std::vector<double> stills;      ///< inclinations (degrees) of ortho stills
    int still_size = 256;
    std::string flyby;               ///< a fly-by preset; empty: none
    int frames = 0;
    int flyby_width = 640, flyby_height = 360;
    int dome = 0;                    ///< > 0: the fly-by as dome x dome domemaster frames
    int chunk = 0;                   ///< frames per Slurm task (0: all of a galaxy's frames in one task)
    bool hasFlyby() const { return !flyby.empty() && frames > 0; }
    /// A canonical text of every field, for the resume hash.
    std::string describe() const;
};

struct CatalogGalaxy {
    std::string name;
    std::string visible, stars;           ///< absolute paths
    std::vector<std::string> dust;        ///< absolute paths
    std::vector<std::string> recon_args; ///< the recon flags (without inputs, -o, --threads): "--quality", "draft", ...
    RenderPlan renders;                   ///< [defaults.renders] with its own [galaxy.renders] keys on top
};

struct Catalog {
    std::string path;  ///< the catalogue file
    RenderPlan renders; ///< [defaults.renders]; each galaxy's own plan is CatalogGalaxy::renders
    std::vector<CatalogGalaxy> galaxies;
};

/// Reads and validates a catalogue. Throws IoError (unreadable file) or InputError listing every problem.
Catalog loadCatalog(const std::string& path);

/// The kinds of values the recon options take, and a key's spec: recon's own option table (recon/recon_options.h).
using CatalogValue = OptionKind;
using CatalogKey = OptionSpec;
/// The recon options a catalogue may set ([defaults] and [[galaxy]]): reconOptionTable(), the table the recon CLI's
/// flags are made from.
const std::vector<CatalogKey>& catalogReconKeys();

/// 64-bit FNV-1a, as 16 hex digits: of a text, and of the text with the contents of files appended.
std::string hashText(const std::string& text);
std::string hashFiles(const std::vector<std::string>& files, const std::string& text); ///< throws IoError

/// The key that decides whether a galaxy's reconstruction is up to date: its input files' contents and its recon
/// options (and the tool's version).
std::string reconKey(const CatalogGalaxy& g);
/// The key of its renders (the render plan, on top of the reconstruction's key).
std::string rendersKey(const CatalogGalaxy& g, const RenderPlan& r);

} // namespace galaxy
