#pragma once
// `galaxyvdb batch --slurm`: the catalogue as Slurm jobs, with the same folder, outputs and resume rules as a local
// run (batch.h). Three jobs, their scripts kept in DIR/slurm/ (with submit.sh, which submits them again as they are):
//
//   recon.sbatch     a job array, one task per galaxy that needs its reconstruction or stills
//                    (`galaxyvdb batch CATALOG -o DIR --task recon --index I`)
//   flyby.sbatch     a job array over the fly-by frame chunks still missing, after the first (afterany)
//                    (`--task flyby --index K`: the K-th chunk of DIR/plan.json, rendered with flyby --start/--end)
//   collect.sbatch   one task after both (afterany): each galaxy's final state, summary.json and index.html
//
// Galaxies that are up to date get no task. Task logs go to DIR/slurm/logs/.
#include "galaxy/batch/batch.h"

#include <string>
#include <vector>

namespace galaxy {

struct SlurmOptions {
    std::string partition;  ///< empty: the cluster's default
    std::string time;       ///< per task, as sbatch --time takes it; empty: the partition's default
    int cpus_per_task = 2;
};

struct SlurmSubmission {
    std::string recon_job, flyby_job, collect_job; ///< job ids ("" where there was nothing to submit)
    int recon_tasks = 0, flyby_tasks = 0;
};

/// Plans the run (DIR/plan.json), writes the scripts and submits them with sbatch (found on PATH). Throws IoError
/// when sbatch is missing or refuses a job (its message included).
SlurmSubmission submitSlurm(const Catalog& c, const BatchOptions& o, const SlurmOptions& s);

/// The K-th fly-by chunk of DIR/plan.json: the galaxy's index in the catalogue and its frame range.
struct PlannedChunk {
    size_t galaxy = 0;
    int first = 0, last = 0;
};
PlannedChunk plannedChunk(const Catalog& c, const std::string& dir, int k); ///< throws InputError when out of range

/// The collect step: finishGalaxy for every galaxy, then summary.json and index.html.
std::vector<GalaxyOutcome> collectBatch(const Catalog& c, const std::string& dir);

/// The path of `program` on PATH ("" when missing).
std::string findProgram(const std::string& program);

} // namespace galaxy
