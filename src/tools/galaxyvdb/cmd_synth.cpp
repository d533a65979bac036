// galaxyvdb synth: the synthetic galaxy of MODEL.md §8 as a sparse VDB.
#include "commands.h"

#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "galaxy/vdb/volume_io.h"

#include <filesystem>
#include <iostream>
#include <memory>

namespace galaxyvdb {

void addSynthCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::string out;
        galaxy::SynthOptions synth;
        galaxy::PTableOptions table;
        bool half = false, emission = false, quiet = false;
        int threads = 0;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("synth", "Make the synthetic spiral galaxy (ground truth for tests and the demo)");
    c->add_option("-o,--output", o->out, "Output VDB file")->required();
    c->add_option("--seed", o->synth.seed, "Random seed (noise)")->capture_default_str();
    c->add_option("--resolution", o->synth.resolution, "Voxels across the disk (height = resolution/4), multiple of 8")
        ->capture_default_str();
    c->add_option("--clumps", o->synth.clumps, "Dust clouds (and half as many knots) as 3D blobs, 0..100000 (0: none)")
        ->check(CLI::Range(0, 100000))->capture_default_str();
    c->add_option("--albedo", o->synth.albedo, "Dust albedo in (0, 1]")->capture_default_str();
    c->add_option("--direct-emission", o->synth.direct_emission, "Direct star-light weight epsilon >= 0")->capture_default_str();
    c->add_option("--table-entries", o->table.entries, "P table entries")->capture_default_str();
    c->add_option("--table-photons", o->table.photons, "P table photons per entry")->capture_default_str();
    c->add_flag("--half", o->half, "Store the float grids as 16-bit half");
    c->add_flag("--bake-emission", o->emission, "Also write the optional vec3 'emission' grid (j_c baked per channel)");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o] { run = [o] {
        limitThreads(o->threads);
        Progress p("synth", o->quiet);
        galaxy::SynthResult g = galaxy::synthesizeGalaxy(o->synth, o->table);
        g.volume.provenance["command_line"] = commandLine();
        if (o->emission) g.volume.emission = galaxy::bakeEmission(g.volume);
        galaxy::writeVolume(o->out, g.volume, {.half = o->half});
        p.done();
        std::cout << o->out << ": density " << g.volume.density->activeVoxelCount() << " active voxels, illumination "
                  << g.volume.illumination->activeVoxelCount() << " active voxels, voxel size "
                  << g.volume.voxelSize() << " kpc, " << std::filesystem::file_size(o->out) << " bytes\n";
        return 0;
    }; });
}

} // namespace galaxyvdb
