#pragma once
// The reconstruction's output folder with the choice of replacing a folder recon did not write.
//
//   galaxy::writeReconOutputs("out/m81", r, {}, nullptr, /*force=*/false);
#include "galaxy/recon/recon.h"

namespace galaxy {

/// writeReconOutputs of recon.h (which is this with force false). `dir` is replaced only when it is
/// missing, empty or written by galaxyvdb recon (galaxy/core/atomic_dir.h); any other folder is
/// refused with an IoError naming it, before anything is written, unless `force`.
void writeReconOutputs(const std::string& dir, const ReconResult& r, const DisplayOptions& display,
                       const std::atomic<bool>* cancel, bool force);

} // namespace galaxy
