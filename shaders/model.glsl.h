// galaxyvdb radiance model, per-sample maths (MODEL.md §3-5), written once for every renderer.
//
// This header compiles as C++ (with GLM, which mirrors GLSL) and as GLSL 4.50 (define GX_GLSL and
// paste the text after `#version 450`, as PNanoVDB.h is used; GLSL has no #include). The CPU
// ray-marcher (src/galaxy/render/raymarch.cpp) and the GLSL viewer call the same functions, so the
// two cannot drift apart. Rules that keep it portable: free functions, no templates, pointers,
// exceptions or std::; parameter blocks made of vec4 only (one layout for C++, std140 and std430).
//
// Host contract for the scattering table P(tau; a) (MODEL.md §6):
//   C++ : pass a GxPTable (pointer + size) where GX_PTABLE_PARAM appears;
//   GLSL: define `float gx_ptable_fetch(int i)` (e.g. texelFetch of a 1D texture) before this text.
#ifndef GX_MODEL_GLSL_H
#define GX_MODEL_GLSL_H

#ifdef GX_GLSL
#define GX_INOUT(T) inout T
#define GX_IN(T) in T
#define GX_FN
#define GX_PTABLE_PARAM
#define GX_PTABLE_PASS
#define GX_PTABLE_AT(i) gx_ptable_fetch(i)
#else
#include <glm/glm.hpp>
namespace gx {
using glm::clamp;
using glm::exp;
using glm::max;
using glm::min;
using glm::mix;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
/// The P table as the C++ host passes it: `count` entries evenly spaced on [0, tau_max].
struct GxPTable {
    const float* data;
    int count;
};
#define GX_INOUT(T) T&
#define GX_IN(T) const T&
#define GX_FN inline
#define GX_PTABLE_PARAM GX_IN(GxPTable) ptable,
#define GX_PTABLE_PASS ptable,
#define GX_PTABLE_AT(i) ptable.data[(i)]
#endif

/// Model parameters, 16-byte aligned (same layout in C++ and in a std140/std430 block).
struct GxModel {
    vec4 ratio_albedo; // xyz: CCM89 extinction ratios r_c = A(lambda_c)/A(V); w: albedo a in (0, 1]
    vec4 star_eps;     // xyz: star colour s_c; w: direct-emission weight epsilon >= 0
    vec4 voxel;        // x: voxel size l (world units); y: tau_max of the P table; z: P entries; w: 0
};

/// phi(x) = (1 - e^-x) / x = -expm1(-x)/x, phi(0) = 1, accurate to float precision for all x >= 0.
/// GLSL has no expm1: below 0.1 a Taylor series (truncation < 1.4e-8 relative) avoids the
/// cancellation of 1 - e^-x.
GX_FN float gx_phi(float x)
{
    if (x < 0.1f) { // float literals: C++ and GLSL evaluate this in the same (float) precision
        return 1.0f - x * (0.5f - x * (1.0f / 6.0f - x * (1.0f / 24.0f - x * (1.0f / 120.0f))));
    }
    return (1.0f - exp(-x)) / x;
}

GX_FN vec3 gx_phi3(vec3 x)
{
    return vec3(gx_phi(x.x), gx_phi(x.y), gx_phi(x.z));
}

/// P(tau): linear interpolation in the table, tau clamped to [0, tau_max] (MODEL.md §6).
GX_FN float gx_p_lookup(GX_PTABLE_PARAM float tau, GX_IN(GxModel) m)
{
    float tau_max = m.voxel.y;
    int n = int(m.voxel.z);
    float u = clamp(tau / tau_max, 0.0f, 1.0f) * float(n - 1);
    int i = min(int(u), n - 2);
    float f = u - float(i);
    return mix(GX_PTABLE_AT(i), GX_PTABLE_AT(i + 1), f);
}

/// kappa_c = r_c * kappa_V: per-channel extinction per world unit (MODEL.md §3).
GX_FN vec3 gx_kappa(float kappa_V, GX_IN(GxModel) m)
{
    return vec3(m.ratio_albedo.x, m.ratio_albedo.y, m.ratio_albedo.z) * kappa_V;
}

/// P(pi_sct,c) per channel: the fraction of the light arriving at a voxel that it scatters toward the
/// observer, at its scattering depth pi_sct,c = a * kappa_c * l (MODEL.md §4, paper eq. 1).
GX_FN vec3 gx_voxel_p(GX_PTABLE_PARAM float kappa_V, GX_IN(GxModel) m)
{
    vec3 pi_sct = gx_kappa(kappa_V, m) * (m.ratio_albedo.w * m.voxel.x);
    return vec3(gx_p_lookup(GX_PTABLE_PASS pi_sct.x, m), gx_p_lookup(GX_PTABLE_PASS pi_sct.y, m),
                gx_p_lookup(GX_PTABLE_PASS pi_sct.z, m));
}

/// j_c = s_c * c_c * L_ill * (P(sigma_c * l) + epsilon) / l with the star-colour map c (MODEL.md §2, §4; 1
/// where the volume has none): scattered plus direct star light per unit length (paper eq. 1).
GX_FN vec3 gx_source_tinted(GX_PTABLE_PARAM float kappa_V, float L_ill, vec3 tint, GX_IN(GxModel) m)
{
    float l = m.voxel.x;
    vec3 P = gx_voxel_p(GX_PTABLE_PASS kappa_V, m);
    vec3 s = vec3(m.star_eps.x, m.star_eps.y, m.star_eps.z) * tint;
    return s * (L_ill / l) * (P + vec3(m.star_eps.w));
}

/// The same without a star-colour map (c = 1), kept separate so that single-colour volumes render bit for bit
/// as before the map existed.
GX_FN vec3 gx_source(GX_PTABLE_PARAM float kappa_V, float L_ill, GX_IN(GxModel) m)
{
    float l = m.voxel.x;
    vec3 P = gx_voxel_p(GX_PTABLE_PASS kappa_V, m);
    vec3 s = vec3(m.star_eps.x, m.star_eps.y, m.star_eps.z);
    return s * (L_ill / l) * (P + vec3(m.star_eps.w));
}

/// Integrate one step of length ds exactly as a homogeneous segment (MODEL.md §5, paper eq. 2):
/// L += T * j * ds * phi(kappa ds);  T *= exp(-kappa ds). Stable for kappa ds = 0 and huge.
GX_FN void gx_integrate_segment(vec3 kappa, vec3 j, float ds, GX_INOUT(vec3) T, GX_INOUT(vec3) L)
{
    vec3 x = kappa * ds;
    L += T * j * (ds * gx_phi3(x));
    T *= exp(-x);
}

/// One ray-march sample: kappa_V and L_ill at the step's midpoint, step length ds (world units).
GX_FN void gx_march_sample(GX_PTABLE_PARAM float kappa_V, float L_ill, float ds, GX_IN(GxModel) m,
                           GX_INOUT(vec3) T, GX_INOUT(vec3) L)
{
    gx_integrate_segment(gx_kappa(kappa_V, m), gx_source(GX_PTABLE_PASS kappa_V, L_ill, m), ds, T, L);
}

/// One sample of a volume with a star-colour map: `tint` is c at the step's midpoint.
GX_FN void gx_march_sample_tinted(GX_PTABLE_PARAM float kappa_V, float L_ill, vec3 tint, float ds, GX_IN(GxModel) m,
                                  GX_INOUT(vec3) T, GX_INOUT(vec3) L)
{
    gx_integrate_segment(gx_kappa(kappa_V, m), gx_source_tinted(GX_PTABLE_PASS kappa_V, L_ill, tint, m), ds, T, L);
}

/// max_c T_c, compared against t_min for early ray termination.
GX_FN float gx_max_transmittance(vec3 T)
{
    return max(T.x, max(T.y, T.z));
}

#ifndef GX_GLSL
} // namespace gx
#endif

#endif // GX_MODEL_GLSL_H
