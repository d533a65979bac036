// galaxyvdb GLSL ray-marcher (fragment stage), the GPU twin of src/galaxy/render/raymarch.cpp.
// The loader (marchFragmentSource in src/galaxy/gpu/gpu_renderer.cpp, from the text shaders/embed.cmake
// embeds) assembles, in order: `#version 450`, GX_GLSL and
// PNANOVDB_GLSL defines, the NanoVDB storage buffer, PNanoVDB.h, ptable.glsl, model.glsl.h,
// camera.glsl.h, this file.
//
// Same model, same steps as the CPU reference: rays are clipped to the same index-space box and
// stepped from the entry (camera.glsl.h's gx_clip and gx_step_midpoint, which the CPU calls too),
// sampled at the steps' midpoints with trilinear interpolation, and each
// step is integrated by gx_march_sample (model.glsl.h). Empty space is skipped through the NanoVDB
// tree: where the density grid (whose topology is the dilated union of all grids) has no leaf, the
// node's cube holds only zero samples, and the march jumps to the first midpoint past it.

layout(std140, binding = 0) uniform ModelBlock { GxModel gx_model; };

// Per frame, one block (src/galaxy/gpu/gpu_renderer.cpp fills its C++ mirror, FrameBlock): the camera
// of camera.glsl.h, as galaxy::Camera built it, and the march's settings.
struct GxMarch {
    mat4 world_to_index;
    vec4 box_min_step;  // xyz: index-space bounds of the marched region (as the CPU intersector); w: step (voxels)
    vec4 box_max_tmin;  // xyz: upper bounds; w: t_min
    uvec4 grids;        // x, y, z: byte offsets of density, illumination, star-colour map; w: 0 no map, 1 a 3D map,
                        // 2 a plane (read at index z = 0: MODEL.md §2, PlaneBilinear on the CPU)
    vec4 pixel_scale;   // xy: image pixels per render-target pixel (progressive refinement)
};
layout(std140, binding = 1) uniform FrameBlock { GxCamera gx_camera; GxMarch gx_march; };

layout(location = 0) out vec4 o_color;

float gx_read(inout pnanovdb_readaccessor_t acc, ivec3 ijk)
{
    pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
    return pnanovdb_read_float(buf, pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_FLOAT, buf, acc, ijk));
}

// Trilinear interpolation in index space, as openvdb::tools::BoxSampler: corner k of the cell at
// floor(p) is offset (k >> 2, k >> 1 & 1, k & 1) and weighs the product of (1 - w) or w per axis.
ivec3 gx_corner(int k) { return ivec3(k >> 2, (k >> 1) & 1, k & 1); }
float gx_corner_weight(vec3 w, ivec3 o)
{
    vec3 f = mix(vec3(1.0) - w, w, vec3(o));
    return f.x * f.y * f.z;
}

float gx_trilinear(inout pnanovdb_readaccessor_t acc, vec3 p)
{
    ivec3 i = ivec3(floor(p));
    vec3 w = p - floor(p);
    float r = 0.0;
    for (int k = 0; k < 8; ++k) r += gx_corner_weight(w, gx_corner(k)) * gx_read(acc, i + gx_corner(k));
    return r;
}

vec3 gx_read3(inout pnanovdb_readaccessor_t acc, ivec3 ijk)
{
    pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
    pnanovdb_address_t a = pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_VEC3F, buf, acc, ijk);
    return vec3(pnanovdb_read_float(buf, a), pnanovdb_read_float(buf, pnanovdb_address_offset(a, 4u)),
                pnanovdb_read_float(buf, pnanovdb_address_offset(a, 8u)));
}

// The star-colour map, trilinear as gx_trilinear (its background is (1, 1, 1)).
vec3 gx_trilinear3(inout pnanovdb_readaccessor_t acc, vec3 p)
{
    ivec3 i = ivec3(floor(p));
    vec3 w = p - floor(p);
    vec3 r = vec3(0.0);
    for (int k = 0; k < 8; ++k) r += gx_corner_weight(w, gx_corner(k)) * gx_read3(acc, i + gx_corner(k));
    return r;
}

pnanovdb_readaccessor_t gx_accessor(uint addr)
{
    pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
    pnanovdb_grid_handle_t grid;
    grid.address.byte_offset = addr;
    pnanovdb_root_handle_t root = pnanovdb_tree_get_root(buf, pnanovdb_grid_get_tree(buf, grid));
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(acc, root);
    return acc;
}

void main()
{
    vec2 frag_px = gl_FragCoord.xy * gx_march.pixel_scale.xy;
    vec2 px = vec2(frag_px.x, gx_camera.size.y - frag_px.y); // image row 0 at the top, as the CPU
    vec3 o, d;
    if (!gx_camera_ray(px, gx_camera, o, d)) {
        o_color = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
    vec3 oi = (gx_march.world_to_index * vec4(o, 1.0)).xyz;
    vec3 di = normalize((gx_march.world_to_index * vec4(d, 0.0)).xyz);
    float ts, te;
    vec3 T = vec3(1.0), L = vec3(0.0);
    if (gx_clip(oi, di, gx_march.box_min_step.xyz, gx_march.box_max_tmin.xyz, ts, te)) {
        pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
        pnanovdb_readaccessor_t accD = gx_accessor(gx_march.grids.x);
        pnanovdb_readaccessor_t accI = gx_accessor(gx_march.grids.y);
        pnanovdb_readaccessor_t accC = gx_accessor(gx_march.grids.w != 0u ? gx_march.grids.z : gx_march.grids.y);
        float ds = gx_march.box_min_step.w * gx_model.voxel.x;
        int k = 0;
        for (int guard = 0; guard < 1000000; ++guard) {
            float tm = gx_step_midpoint(ts, float(k), gx_march.box_min_step.w);
            if (tm > te) break;
            vec3 p = oi + tm * di;
            ivec3 ijk = ivec3(floor(p));
            int dim = int(pnanovdb_readaccessor_get_dim(PNANOVDB_GRID_TYPE_FLOAT, buf, accD, ijk));
            if (dim > 1) {
                // No leaf here: every sample whose floor lies in this cube is 0. Jump past it.
                vec3 base = vec3(ijk & ivec3(~(dim - 1)));
                float texit = 3.0e38;
                for (int a = 0; a < 3; ++a) {
                    if (abs(di[a]) < 1e-30) continue;
                    float face = di[a] > 0.0 ? base[a] + float(dim) : base[a];
                    texit = min(texit, (face - oi[a]) / di[a]);
                }
                k = max(k + 1, int(ceil((texit - ts) / gx_march.box_min_step.w - 0.5 - 1e-3)));
                continue;
            }
            float kappa = gx_trilinear(accD, p);
            float Lill = gx_trilinear(accI, p);
            if (gx_march.grids.w != 0u) {
                vec3 pc = gx_march.grids.w == 2u ? vec3(p.xy, 0.0) : p;
                gx_march_sample_tinted(kappa, Lill, gx_trilinear3(accC, pc), ds, gx_model, T, L);
            }
            else gx_march_sample(kappa, Lill, ds, gx_model, T, L);
            if (gx_max_transmittance(T) < gx_march.box_max_tmin.w) break;
            k += 1;
        }
    }
    o_color = vec4(L, 1.0);
}
