// galaxyvdb cameras (MODEL.md §9): the ray through a pixel, written once for every renderer.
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
using std::cos;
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

#ifndef GX_GLSL
} // namespace gxc
#endif
#endif // GX_CAMERA_GLSL_H
