#pragma once
// The parameters of the radiance model (MODEL.md §3-6) that every renderer reads from a VDB's
// metadata (§7), and their conversion to the shared shader block (shaders/model.glsl.h).
#include "galaxy/model/p_table.h"
#include "shaders/model.glsl.h"

#include <glm/vec3.hpp>

namespace galaxy {

inline constexpr int kModelVersion = 1;

/// Throws InputError unless 0 < albedo <= 1 (MODEL.md §3: an input error, not a clamp).
void validateAlbedo(double albedo);

struct ModelParams {
    double albedo = 0.6;
    double r_v = 3.1;
    glm::vec3 wavelengths_um{0.65f, 0.55f, 0.45f};
    glm::vec3 extinction_ratio{0.0f}; ///< r_c; derived from wavelengths and r_v by withDefaults
    glm::vec3 star_color{1.0f};       ///< s, linear RGB, >= 0
    double direct_emission = 0.0;     ///< epsilon >= 0 (0 is the paper's model)
    PTable p_table;                   ///< its albedo must equal `albedo`

    /// Default parameters with r_c from CCM89 and a freshly computed P table for `albedo`.
    static ModelParams defaults(double albedo = 0.6, const PTableOptions& table = {});

    /// Throws InputError naming the first invalid field.
    void validate() const;

    /// The shader parameter block for voxel size l (world units).
    gx::GxModel gxModel(double voxel_size) const;
    gx::GxPTable gxTable() const { return {p_table.P.data(), int(p_table.P.size())}; }
};

} // namespace galaxy
