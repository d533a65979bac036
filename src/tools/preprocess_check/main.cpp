// galaxy_preprocess_check IMAGE: the pre-processing chain linked alone against galaxy_preprocess (and galaxy_base),
// so that pre-processing code using a module above it (VDB, rendering, recon) fails to link. Prints the geometry
// `galaxyvdb geometry` would (ctest Layers.PreprocessLinksAlone compares the two).
#include "galaxy/image/image_input.h"
#include "galaxy/preprocess/preprocess.h"

#include <cstdio>
#include <exception>

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: galaxy_preprocess_check IMAGE\n");
        return 2;
    }
    try {
        const galaxy::Preprocessed p = galaxy::preprocess(galaxy::readBand(argv[1]));
        const galaxy::Geometry& g = p.deprojection.geometry;
        std::printf("inclination %.1f deg, PA %.1f deg, centre (%.1f, %.1f) px\n", g.inclination_deg, g.pa_deg, g.cx, g.cy);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "galaxy_preprocess_check: %s\n", e.what());
        return 1;
    }
}
