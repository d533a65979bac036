// galaxyvdb bake: adds the optional vec3 `emission` grid (MODEL.md §2: j_c of §4 baked per channel,
// with the star-colour map where the file has one) to an existing volume, for renderers that only
// do emission + absorption (Blender's "match" material).
//
//   galaxyvdb bake galaxy.vdb -o galaxy_baked.vdb
#include "commands.h"

#include "galaxy/core/error.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume_io.h"

#include <filesystem>
#include <iostream>
#include <memory>

namespace galaxyvdb {

void addBakeCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::string in, out;
        bool half = false, quiet = false;
        int threads = 0;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("bake", "Add the baked vec3 'emission' grid (j_c per channel) to a galaxy VDB");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_option("-o,--output", o->out, "Output VDB file (may be the input: it is replaced only when complete)")->required();
    c->add_flag("--half", o->half, "Store the float grids as 16-bit half");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o] { run = [o] {
        limitThreads(o->threads);
        if (std::filesystem::path(o->out).extension() != ".vdb")
            throw galaxy::InputError("-o " + o->out + ": the output must be a .vdb file");
        galaxy::GalaxyVolume vol = galaxy::readVolume(o->in);
        for (const auto& w : vol.warnings) std::cerr << "galaxyvdb bake: " << o->in << ": warning: " << w << "\n";
        const bool had = bool(vol.emission);
        vol.emission = galaxy::bakeEmission(vol);
        vol.provenance["emission_baked_by"] = "galaxyvdb bake";
        galaxy::WriteOptions wo;
        wo.half = o->half;
        galaxy::writeVolume(o->out, vol, wo);
        if (!o->quiet) {
            std::cerr << "bake: " << (had ? "replaced the" : "added an") << " 'emission' grid of "
                      << vol.emission->activeVoxelCount() << " voxels" << (vol.star_color_map ? " (with the star-colour map)" : "")
                      << " -> " << o->out << "\n";
        }
        return 0;
    }; });
}

} // namespace galaxyvdb
