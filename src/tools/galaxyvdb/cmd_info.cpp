// galaxyvdb info: what a VDB holds (grids, types, active voxels, bounds, voxel size, memory, file
// size, metadata) and whether it is a valid galaxy volume.
#include "commands.h"

#include "galaxy/vdb/volume_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>

#include <iostream>
#include <memory>

namespace galaxyvdb {

void addInfoCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::string in;
        bool json = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("info", "Describe a VDB file");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_flag("--json", o->json, "Print JSON");
    c->callback([&run, o] { run = [o] {
        const nlohmann::json j = galaxy::describeVolumeFile(o->in);
        if (o->json) {
            std::cout << j.dump(2) << "\n";
            return 0;
        }
        std::cout << j["file"].get<std::string>() << ": " << j["file_size_bytes"] << " bytes\n";
        for (const auto& g : j["grids"]) {
            std::cout << "  grid '" << g["name"].get<std::string>() << "': " << g["type"].get<std::string>() << ", "
                      << g["class"].get<std::string>() << ", " << g["active_voxels"] << " active voxels, "
                      << g["memory_bytes"] << " bytes in memory" << (g["saved_as_half"].get<bool>() ? ", saved as half" : "")
                      << "\n    voxel size " << g["voxel_size"][0];
            if (g.contains("index_bounds")) {
                std::cout << ", index bounds " << g["index_bounds"].dump() << ", world bounds " << g["world_bounds"].dump()
                          << ", " << 100.0 * g["active_fraction_of_bounds"].get<double>() << "% of its bounds active";
            }
            std::cout << "\n";
        }
        std::cout << "  metadata:\n";
        for (const auto& [k, v] : j["metadata"].items()) {
            // Short: strings as they are, other values as compact JSON, long ones cut (--json has them whole).
            std::string t = v.is_string() ? v.get<std::string>() : v.dump();
            const auto num = [](const nlohmann::json& x) {
                char b[32];
                std::snprintf(b, sizeof b, "%.6g", x.get<double>());
                return std::string(b);
            };
            if (v.is_number_float()) t = num(v);
            if (v.is_array() && !v.empty() && std::all_of(v.begin(), v.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
                t = "[";
                for (size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + num(v[i]);
                t += "]";
            }
            if (t.size() > 100) t = t.substr(0, 97) + "...";
            std::cout << "    " << k << " = " << t << "\n";
        }
        const auto& gv = j["galaxy_volume"];
        if (gv["valid"].get<bool>()) {
            std::cout << "  valid galaxy volume\n";
            for (const auto& w : gv["warnings"]) std::cout << "  warning: " << w.get<std::string>() << "\n";
        } else {
            std::cout << "  NOT a valid galaxy volume: " << gv["problem"].get<std::string>() << "\n";
        }
        return 0;
    }; });
}

} // namespace galaxyvdb
