#include "galaxy/model/model_params.h"

#include "galaxy/core/error.h"
#include "galaxy/model/extinction.h"

#include <cmath>
#include <sstream>

namespace galaxy {

void validateAlbedo(double albedo)
{
    if (!(albedo > 0.0 && albedo <= 1.0)) {
        std::ostringstream os;
        os << "albedo must be in (0, 1], got " << albedo;
        throw InputError(os.str());
    }
}

ModelParams ModelParams::defaults(double albedo, const PTableOptions& table)
{
    ModelParams m;
    m.albedo = albedo;
    m.extinction_ratio = extinctionRatios(m.wavelengths_um, m.r_v);
    PTableOptions opt = table;
    opt.albedo = albedo;
    m.p_table = computePTable(opt).table;
    return m;
}

namespace {
bool finiteNonNegative(const glm::vec3& v)
{
    for (int c = 0; c < 3; ++c)
        if (!std::isfinite(v[c]) || v[c] < 0.0f) return false;
    return true;
}
} // namespace

void ModelParams::validate() const
{
    validateAlbedo(albedo);
    if (!(r_v > 0.0) || !std::isfinite(r_v)) throw InputError("r_v must be positive");
    if (!finiteNonNegative(extinction_ratio)) throw InputError("extinction_ratio must be finite and >= 0");
    if (!finiteNonNegative(star_color)) throw InputError("star_color must be finite and >= 0");
    if (!(direct_emission >= 0.0) || !std::isfinite(direct_emission))
        throw InputError("direct_emission must be finite and >= 0");
    if (p_table.P.size() < 2) throw InputError("p_table needs at least 2 entries");
    if (!(p_table.tau_max > 0.0) || !std::isfinite(p_table.tau_max)) throw InputError("p_table_tau_max must be positive");
    for (float p : p_table.P)
        if (!std::isfinite(p) || p < 0.0f || p > 1.0f) throw InputError("p_table values must be in [0, 1]");
    if (std::abs(p_table.albedo - albedo) > 1e-6) {
        std::ostringstream os;
        os << "p_table was computed for albedo " << p_table.albedo << " but the model's albedo is " << albedo;
        throw InputError(os.str());
    }
}

gx::GxModel ModelParams::gxModel(double voxel_size) const
{
    gx::GxModel g;
    g.ratio_albedo = gx::vec4(extinction_ratio, float(albedo));
    g.star_eps = gx::vec4(star_color, float(direct_emission));
    g.voxel = gx::vec4(float(voxel_size), float(p_table.tau_max), float(p_table.P.size()), 0.0f);
    return g;
}

} // namespace galaxy
