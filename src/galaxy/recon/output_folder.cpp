// The reconstruction's output folder: see output_folder.h.
#include "galaxy/recon/output_folder.h"

#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/recon/report_html.h"
#include "galaxy/vdb/volume_io.h"

#include <tbb/task_group.h>

#include <cstdint>
#include <filesystem>

namespace galaxy {
namespace {

namespace fs = std::filesystem;

ImageRGB grey(const std::vector<float>& m, int n)
{
    ImageRGB img(n, n);
    for (size_t q = 0; q < m.size(); ++q) img.data[3 * q] = img.data[3 * q + 1] = img.data[3 * q + 2] = m[q];
    return img;
}

// Throws Cancelled once `cancel` is set: called between the files.
struct Check {
    const std::atomic<bool>* cancel;
    void operator()() const
    {
        if (cancel && cancel->load()) throw Cancelled();
    }
};

// The EXR maps and the EXR previews (linear values).
void writeMaps(const fs::path& tmp, const ReconResult& r, const Check& check)
{
    const ImageAttributes attrs{{"source", "galaxyvdb recon"}};
    check();
    writeExr((tmp / "deprojected.exr").string(), finiteOrZero(r.deprojected), false, attrs);
    check();
    writeExr((tmp / "render_initial.exr").string(), r.render_initial, false, attrs);
    check();
    writeExr((tmp / "render_final.exr").string(), r.render_final, false, attrs);
    check();
    writeExr((tmp / "residual.exr").string(), finiteOrZero(r.residual), false, attrs);
    check();
    writeExr((tmp / "render_60.exr").string(), r.render_60, false, attrs);
    if (r.observed.width > 0) {
        check();
        writeExr((tmp / "observed.exr").string(), r.observed, false,
                 {{"source", "galaxyvdb recon"}, {"view", "the volume at the measured geometry on the visible input's pixel grid"},
                  {"unit", "the visible input normalised by its 99.9th luminance percentile"}});
    }
    check();
    writeExr((tmp / "dust_map.exr").string(), grey(r.D, r.n), false, {{"source", "galaxyvdb recon"}, {"unit", "V-band face-on optical depth"}});
    check();
    writeExr((tmp / "star_map.exr").string(), grey(r.S, r.n), false, {{"source", "galaxyvdb recon"}, {"unit", "face-on star light (normalised)"}});
    // The perspective preview and the close-up (report.html shows them as PNGs).
    check();
    if (r.perspective.width > 0) writeExr((tmp / "perspective.exr").string(), r.perspective, false, attrs);
    check();
    if (r.closeup.width > 0) writeExr((tmp / "closeup.exr").string(), r.closeup, false, attrs);
}

} // namespace

void writeReconOutputs(const std::string& dir, const ReconResult& r, const DisplayOptions& display,
                       const std::atomic<bool>* cancel, bool force)
{
    const Check check{cancel};
    // Built in a sibling folder that replaces `dir` whole when complete, and only a folder recon wrote.
    AtomicDir out(dir, "recon", force);
    const fs::path tmp = out.tempPath();
    {
        // galaxy.vdb and the EXR maps are written while this thread draws the report's figures (M81 standard: 0.35 s
        // of files one after the other); fit.json and the page, which give galaxy.vdb's size, when all are done.
        tbb::task_group files;
        files.run([&] {
            check();
            writeVolume((tmp / "galaxy.vdb").string(), r.volume, {.half = r.half_grids});
        });
        files.run([&] { writeMaps(tmp, r, check); });
        ReconReport rep = r.report;
        const auto finished = [&]() -> const ReconReport& {
            files.wait(); // rethrows what a file's task threw
            rep.vdb_file_bytes = std::int64_t(fs::file_size(tmp / "galaxy.vdb"));
            check();
            writeFileAtomically((tmp / "fit.json").string(), toJson(rep).dump(2) + "\n");
            return rep;
        };
        try {
            writeReportHtml(tmp.string(), r, finished, display, check); // its PNG figures, then the page
        } catch (...) {
            files.cancel();
            try {
                files.wait(); // no task may still write into the folder `out` removes
            } catch (...) {
            }
            throw;
        }
    } // on an exception `out` removes the temporary folder
    check();
    out.commit(); // swap the finished folder in; an existing one is replaced only now
}

} // namespace galaxy
