// galaxyvdb cameras (MODEL.md §9): the ray through a pixel and its march interval, written once for every
// renderer.
//
// Like model.glsl.h this compiles as C++ and as GLSL 4.50 (define GX_GLSL and paste the text after
// the model header). galaxy::Camera (src/galaxy/render/camera.cpp) builds a GxCamera from its spec
// and calls gx_camera_ray for every CPU ray; the GLSL ray-marcher (shaders/march.glsl) receives the
// same block as a uniform block and calls the same function, so a camera convention has one
// definition. C++ evaluates it in double precision (namespace gxc: vec* are glm::dvec*), GLSL in
// float; the block is uploaded as five float vec4 (std140).
#ifndef GX_CAMERA_GLSL_H
#define GX_CAMERA_GLSL_H

#ifdef GX_GLSL
#define GXC_IN(T) in T
#define GXC_OUT(T) out T
#define GXC_FN
#define gxc_real float
#else
#include <glm/glm.hpp>
#include <cmath>
namespace gxc {
using vec2 = glm::dvec2;
using vec3 = glm::dvec3;
using vec4 = glm::dvec4;
using gxc_real = double;
using glm::normalize;
using std::abs;
using std::cos;
using std::max;
using std::min;
using std::sin;
using std::sqrt;
using std::tan;
#define GXC_IN(T) const T&
#define GXC_OUT(T) T&
#define GXC_FN inline
#endif

/// A camera frame and projection: 16-byte rows, the same layout in C++ (as float on upload) and std140.
struct GxCamera {
    vec4 position_type; // xyz: position (world); w: 0 ortho, 1 perspective, 2 fisheye
    vec4 right_fov;     // xyz: right (unit); w: fov in radians (perspective vertical, fisheye full)
    vec4 up_width;      // xyz: up (unit); w: ortho image width in world units
    vec4 back_height;   // xyz: back (unit; the camera looks along -back); w: ortho image height
    vec4 size;          // xy: image size in pixels; zw: 0
};

/// The ray through the continuous pixel position px (pixel centres at i + 0.5; row 0 at the top):
/// ortho: parallel rays from the image plane through the position; perspective: from the position
/// through the image plane at tan(fov/2); fisheye: equidistant azimuthal, the angle from the axis
/// proportional to the radius in the inscribed circle, fov/2 at the rim. False outside the circle.
GXC_FN bool gx_camera_ray(GXC_IN(vec2) px, GXC_IN(GxCamera) c, GXC_OUT(vec3) origin, GXC_OUT(vec3) dir)
{
    gxc_real W = c.size.x;
    gxc_real H = c.size.y;
    vec3 right = vec3(c.right_fov.x, c.right_fov.y, c.right_fov.z);
    vec3 up = vec3(c.up_width.x, c.up_width.y, c.up_width.z);
    vec3 back = vec3(c.back_height.x, c.back_height.y, c.back_height.z);
    origin = vec3(c.position_type.x, c.position_type.y, c.position_type.z);
    if (c.position_type.w < 0.5) {
        gxc_real u = (px.x / W - 0.5) * c.up_width.w;
        gxc_real v = (0.5 - px.y / H) * c.back_height.w;
        origin = origin + u * right + v * up;
        dir = -back;
        return true;
    }
    if (c.position_type.w < 1.5) {
        gxc_real t = tan(0.5 * c.right_fov.w);
        gxc_real u = (2.0 * px.x / W - 1.0) * t * (W / H);
        gxc_real v = (1.0 - 2.0 * px.y / H) * t;
        dir = normalize(-back + u * right + v * up);
        return true;
    }
    gxc_real s = min(W, H);
    gxc_real u = (2.0 * px.x - W) / s;
    gxc_real v = (H - 2.0 * px.y) / s;
    gxc_real rr = sqrt(u * u + v * v);
    if (rr > 1.0) {
        dir = vec3(0.0, 0.0, -1.0);
        return false;
    }
    gxc_real theta = rr * 0.5 * c.right_fov.w;
    gxc_real cu = rr > 0.0 ? u / rr : 0.0;
    gxc_real cv = rr > 0.0 ? v / rr : 0.0;
    dir = normalize(cos(theta) * -back + sin(theta) * (cu * right + cv * up));
    return true;
}

// ---- The march of one ray, in the grid's index space ----------------------------------------------------
// Both renderers map the camera ray to index space (the grid's affine transform), clip it to the march box
// (the faces of the dilated active region's leaf nodes) and step from the entry, sampling at step midpoints.
// What each then samples with is its own library's: OpenVDB accessors and BoxSampler on the CPU, PNanoVDB
// reads in GLSL, with empty space skipped through each one's tree (VolumeRayIntersector; NanoVDB node dims).

/// The part [t0, t1] (t0 >= 0) of the ray o + t d inside the box [bmin, bmax] (the slab method, as
/// openvdb::math::Ray::clip); false when the ray misses it. A direction component below 1e-30 counts as 0.
GXC_FN bool gx_clip(GXC_IN(vec3) o, GXC_IN(vec3) d, GXC_IN(vec3) bmin, GXC_IN(vec3) bmax, GXC_OUT(gxc_real) t0,
                    GXC_OUT(gxc_real) t1)
{
    t0 = 0.0;
    t1 = 3.0e38;
    for (int i = 0; i < 3; ++i) {
        if (abs(d[i]) < 1e-30) {
            if (o[i] < bmin[i] || o[i] > bmax[i]) return false;
            continue;
        }
        gxc_real a = (bmin[i] - o[i]) / d[i];
        gxc_real b = (bmax[i] - o[i]) / d[i];
        if (a > b) {
            gxc_real tmp = a;
            a = b;
            b = tmp;
        }
        t0 = max(t0, a);
        t1 = min(t1, b);
        if (t0 > t1) return false;
    }
    return true;
}

/// The midpoint of march step k: steps of length h anchored at the entry ts, the same with and without
/// empty-space skipping.
GXC_FN gxc_real gx_step_midpoint(gxc_real ts, gxc_real k, gxc_real h) { return ts + (k + 0.5) * h; }

#ifndef GX_GLSL
} // namespace gxc
#endif
#endif // GX_CAMERA_GLSL_H
