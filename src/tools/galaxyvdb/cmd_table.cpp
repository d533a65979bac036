// galaxyvdb table: the Monte-Carlo scattering table P(tau; a) of MODEL.md §6 as CSV.
#include "commands.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/model/p_table.h"

#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

namespace galaxyvdb {

void addTableCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::string out;
        galaxy::PTableOptions table;
        int threads = 0;
        bool quiet = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("table", "Compute the scattering table P(tau) by Monte Carlo (CSV: tau,P)");
    c->add_option("-o,--output", o->out, "Output CSV file")->required();
    c->add_option("--albedo", o->table.albedo, "Dust albedo in (0, 1]")->capture_default_str();
    c->add_option("--entries", o->table.entries, "Table entries on [0, tau_max]")->capture_default_str();
    c->add_option("--photons", o->table.photons, "Photons per entry")->capture_default_str();
    c->add_option("--seed", o->table.seed, "Random seed")->capture_default_str();
    c->add_option("--tau-max", o->table.tau_max, "Largest tabulated scattering depth")->capture_default_str();
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o] { run = [o] {
        checkCsvOutput(o->out);
        limitThreads(o->threads);
        Progress p("table", o->quiet);
        const galaxy::PTableResult r = galaxy::computePTable(o->table);
        std::ostringstream f;
        f.precision(9);
        f << "tau,P\n";
        for (size_t i = 0; i < r.table.P.size(); ++i) f << r.table.tauAt(int(i)) << "," << r.table.P[i] << "\n";
        galaxy::writeFileAtomically(o->out, f.str());
        p.done();
        return 0;
    }; });
}

} // namespace galaxyvdb
