#include "galaxy/gpu/gl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstring>
#include <string>
#include <vector>

namespace galaxy {

namespace {

bool isSoftwareDevice(EGLDeviceEXT dev)
{
    const char* ext = eglQueryDeviceStringEXT(dev, EGL_EXTENSIONS);
    return ext && std::strstr(ext, "EGL_MESA_device_software");
}

EGLDisplay openDevice(bool hardware, std::string& tried)
{
    if (!epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device") ||
        !epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration"))
        return EGL_NO_DISPLAY;
    EGLDeviceEXT devices[16];
    EGLint n = 0;
    if (!eglQueryDevicesEXT(16, devices, &n)) return EGL_NO_DISPLAY;
    for (EGLint i = 0; i < n; ++i) {
        if (isSoftwareDevice(devices[i]) == hardware) continue;
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) return d;
        tried += hardware ? " device (failed)" : " software device (failed)";
    }
    return EGL_NO_DISPLAY;
}

EGLDisplay openDisplay(std::string& tried)
{
    // A hardware GPU through the device platform first (NVIDIA; with libglvnd, Mesa's surfaceless
    // platform is also offered there and would give the llvmpipe software renderer).
    if (EGLDisplay d = openDevice(true, tried); d != EGL_NO_DISPLAY) return d;
    // Mesa: the surfaceless platform needs no display server (llvmpipe, or a Mesa GPU driver).
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) return d;
        tried += " surfaceless (failed)";
    }
    return openDevice(false, tried);
}

} // namespace

HeadlessGl::HeadlessGl()
{
    std::string tried;
    EGLDisplay dpy = EGL_NO_DISPLAY;
    try {
        dpy = openDisplay(tried);
    } catch (...) {
        dpy = EGL_NO_DISPLAY;
    }
    if (dpy == EGL_NO_DISPLAY) {
        throw GpuError("no headless EGL display (tried:" + (tried.empty() ? std::string(" none available") : tried) +
                       "); install Mesa's EGL (libegl-mesa0) or an NVIDIA driver");
    }
    mDisplay = dpy;
    if (!eglBindAPI(EGL_OPENGL_API)) throw GpuError("EGL cannot bind the desktop OpenGL API");
    // No window: the default EGL_SURFACE_TYPE (window) would match no config on surfaceless.
    const EGLint cfgAttrs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg;
    EGLint count = 0;
    if (!eglChooseConfig(dpy, cfgAttrs, &cfg, 1, &count) || count < 1) throw GpuError("EGL has no OpenGL config");
    const EGLint ctxAttrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctxAttrs);
    if (ctx == EGL_NO_CONTEXT) {
        eglTerminate(dpy);
        throw GpuError("EGL cannot create an OpenGL 4.3 core context (this GPU or driver lacks OpenGL 4.3)");
    }
    mContext = ctx;
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        eglDestroyContext(dpy, ctx);
        eglTerminate(dpy);
        throw GpuError("EGL cannot make a surfaceless context current (EGL_KHR_surfaceless_context missing)");
    }
    mDescription = requireGl43();
}

HeadlessGl::~HeadlessGl()
{
    if (mDisplay) {
        eglMakeCurrent(EGLDisplay(mDisplay), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (mContext) eglDestroyContext(EGLDisplay(mDisplay), EGLContext(mContext));
        eglTerminate(EGLDisplay(mDisplay));
    }
}

std::string requireGl43()
{
    const int version = epoxy_gl_version();
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const char* vstr = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    const std::string desc = std::string("OpenGL ") + (vstr ? vstr : "?") + ", " + (renderer ? renderer : "?");
    if (version < 43) throw GpuError("OpenGL 4.3 or newer is needed, this context has " + desc);
    return desc;
}

} // namespace galaxy
