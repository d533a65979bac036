// galaxyvdb GLSL ray-marcher (fragment stage), the GPU twin of src/galaxy/render/raymarch.cpp.
// The loader (src/galaxy/gpu/shader_sources) assembles, in order: `#version 450`, GX_GLSL and
// PNANOVDB_GLSL defines, the NanoVDB storage buffer, PNanoVDB.h, ptable.glsl, model.glsl.h, this file.
//
// Same model, same steps as the CPU reference: rays are clipped to the same index-space box, steps
// are anchored at the entry and sampled at their midpoints with trilinear interpolation, and each
// step is integrated by gx_march_sample (model.glsl.h). Empty space is skipped through the NanoVDB
// tree: where the density grid (whose topology is the dilated union of all grids) has no leaf, the
// node's cube holds only zero samples, and the march jumps to the first midpoint past it.

layout(std140, binding = 0) uniform ModelBlock { GxModel gx_model; };

uniform int u_camera_type;   // 0 ortho, 1 perspective, 2 fisheye
uniform vec2 u_size;         // full image size in pixels
uniform vec2 u_pixel_scale;  // image pixels per render-target pixel (progressive refinement)
uniform vec3 u_cam_pos;
uniform vec3 u_cam_right;
uniform vec3 u_cam_up;
uniform vec3 u_cam_back;
uniform vec2 u_ortho_extent; // world width and height covered by an ortho image
uniform float u_fov;         // radians: perspective vertical fov, fisheye full fov
uniform mat4 u_world_to_index;
uniform vec3 u_box_min;      // index-space bounds of the marched region (as the CPU intersector)
uniform vec3 u_box_max;
uniform float u_step;        // voxels
uniform float u_t_min;
uniform uint u_density_addr; // byte offsets of the grids in the storage buffer
uniform uint u_illum_addr;
uniform uint u_color_addr;   // the star-colour map (Vec3f), when u_has_color is 1
uniform int u_has_color;

layout(location = 0) out vec4 o_color;

// Camera rays, exactly as galaxy::Camera::ray (src/galaxy/render/camera.cpp).
bool gx_camera_ray(vec2 px, out vec3 origin, out vec3 dir)
{
    float W = u_size.x, H = u_size.y;
    origin = u_cam_pos;
    if (u_camera_type == 0) {
        float u = (px.x / W - 0.5) * u_ortho_extent.x, v = (0.5 - px.y / H) * u_ortho_extent.y;
        origin = u_cam_pos + u * u_cam_right + v * u_cam_up;
        dir = -u_cam_back;
        return true;
    }
    if (u_camera_type == 1) {
        float t = tan(0.5 * u_fov);
        float u = (2.0 * px.x / W - 1.0) * t * (W / H), v = (1.0 - 2.0 * px.y / H) * t;
        dir = normalize(-u_cam_back + u * u_cam_right + v * u_cam_up);
        return true;
    }
    float s = min(W, H);
    float u = (2.0 * px.x - W) / s, v = (H - 2.0 * px.y) / s;
    float rr = sqrt(u * u + v * v);
    if (rr > 1.0) {
        dir = vec3(0.0);
        return false;
    }
    float theta = rr * 0.5 * u_fov;
    float cu = rr > 0.0 ? u / rr : 0.0, cv = rr > 0.0 ? v / rr : 0.0;
    dir = normalize(cos(theta) * -u_cam_back + sin(theta) * (cu * u_cam_right + cv * u_cam_up));
    return true;
}

// Slab clip against [bmin, bmax], as openvdb::math::Ray::intersects.
bool gx_clip(vec3 o, vec3 d, vec3 bmin, vec3 bmax, out float t0, out float t1)
{
    t0 = 0.0;
    t1 = 3.0e38;
    for (int i = 0; i < 3; ++i) {
        if (abs(d[i]) < 1e-30) {
            if (o[i] < bmin[i] || o[i] > bmax[i]) return false;
            continue;
        }
        float a = (bmin[i] - o[i]) / d[i], b = (bmax[i] - o[i]) / d[i];
        if (a > b) { float tmp = a; a = b; b = tmp; }
        t0 = max(t0, a);
        t1 = min(t1, b);
        if (t0 > t1) return false;
    }
    return true;
}

float gx_read(inout pnanovdb_readaccessor_t acc, ivec3 ijk)
{
    pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
    return pnanovdb_read_float(buf, pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_FLOAT, buf, acc, ijk));
}

// Trilinear interpolation in index space, as openvdb::tools::BoxSampler.
float gx_trilinear(inout pnanovdb_readaccessor_t acc, vec3 p)
{
    vec3 f = floor(p);
    ivec3 i = ivec3(f);
    vec3 w = p - f;
    float v000 = gx_read(acc, i), v001 = gx_read(acc, i + ivec3(0, 0, 1));
    float v010 = gx_read(acc, i + ivec3(0, 1, 0)), v011 = gx_read(acc, i + ivec3(0, 1, 1));
    float v100 = gx_read(acc, i + ivec3(1, 0, 0)), v101 = gx_read(acc, i + ivec3(1, 0, 1));
    float v110 = gx_read(acc, i + ivec3(1, 1, 0)), v111 = gx_read(acc, i + ivec3(1, 1, 1));
    float a = mix(mix(v000, v001, w.z), mix(v010, v011, w.z), w.y);
    float b = mix(mix(v100, v101, w.z), mix(v110, v111, w.z), w.y);
    return mix(a, b, w.x);
}

vec3 gx_read3(inout pnanovdb_readaccessor_t acc, ivec3 ijk)
{
    pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
    pnanovdb_address_t a = pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_VEC3F, buf, acc, ijk);
    return vec3(pnanovdb_read_float(buf, a), pnanovdb_read_float(buf, pnanovdb_address_offset(a, 4u)),
                pnanovdb_read_float(buf, pnanovdb_address_offset(a, 8u)));
}

// The star-colour map, trilinear as openvdb::tools::BoxSampler (its background is (1, 1, 1)).
vec3 gx_trilinear3(inout pnanovdb_readaccessor_t acc, vec3 p)
{
    vec3 f = floor(p);
    ivec3 i = ivec3(f);
    vec3 w = p - f;
    vec3 v000 = gx_read3(acc, i), v001 = gx_read3(acc, i + ivec3(0, 0, 1));
    vec3 v010 = gx_read3(acc, i + ivec3(0, 1, 0)), v011 = gx_read3(acc, i + ivec3(0, 1, 1));
    vec3 v100 = gx_read3(acc, i + ivec3(1, 0, 0)), v101 = gx_read3(acc, i + ivec3(1, 0, 1));
    vec3 v110 = gx_read3(acc, i + ivec3(1, 1, 0)), v111 = gx_read3(acc, i + ivec3(1, 1, 1));
    vec3 a = mix(mix(v000, v001, w.z), mix(v010, v011, w.z), w.y);
    vec3 b = mix(mix(v100, v101, w.z), mix(v110, v111, w.z), w.y);
    return mix(a, b, w.x);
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
    vec2 frag_px = gl_FragCoord.xy * u_pixel_scale;
    vec2 px = vec2(frag_px.x, u_size.y - frag_px.y); // image row 0 at the top, as the CPU
    vec3 o, d;
    if (!gx_camera_ray(px, o, d)) {
        o_color = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
    vec3 oi = (u_world_to_index * vec4(o, 1.0)).xyz;
    vec3 di = normalize((u_world_to_index * vec4(d, 0.0)).xyz);
    float ts, te;
    vec3 T = vec3(1.0), L = vec3(0.0);
    if (gx_clip(oi, di, u_box_min, u_box_max, ts, te)) {
        pnanovdb_buf_t buf = pnanovdb_buf_t(0u);
        pnanovdb_readaccessor_t accD = gx_accessor(u_density_addr);
        pnanovdb_readaccessor_t accI = gx_accessor(u_illum_addr);
        pnanovdb_readaccessor_t accC = gx_accessor(u_has_color != 0 ? u_color_addr : u_illum_addr);
        float ds = u_step * gx_model.voxel.x;
        int k = 0;
        for (int guard = 0; guard < 1000000; ++guard) {
            float tm = ts + (float(k) + 0.5) * u_step;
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
                k = max(k + 1, int(ceil((texit - ts) / u_step - 0.5 - 1e-3)));
                continue;
            }
            float kappa = gx_trilinear(accD, p);
            float Lill = gx_trilinear(accI, p);
            if (u_has_color != 0) gx_march_sample_tinted(kappa, Lill, gx_trilinear3(accC, p), ds, gx_model, T, L);
            else gx_march_sample(kappa, Lill, ds, gx_model, T, L);
            if (gx_max_transmittance(T) < u_t_min) break;
            k += 1;
        }
    }
    o_color = vec4(L, 1.0);
}
