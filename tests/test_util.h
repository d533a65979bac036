#pragma once
// Helpers shared by the tests: scratch files and small hand-built volumes with known answers.
#include "galaxy/vdb/volume.h"

#include <string>

namespace galaxy::test {

/// Non-empty world bounds from two corners.
Bounds box(double x0, double y0, double z0, double x1, double y1, double z1);

/// A fresh, empty scratch folder for one test (under the build tree).
std::string scratchDir(const std::string& name);

/// A cube of n^3 voxels of size l centred on the origin, holding constant kappa_V and L_ill.
GalaxyVolume homogeneousCube(int n, double l, float kappa_V, float L_ill, const ModelParams& model);

/// Default model with a small, fast P table (entries 41, 20000 photons).
const ModelParams& fastModel();

} // namespace galaxy::test
