#pragma once
// OpenGL contexts for the GPU renderer: headless through EGL, with no display: a hardware GPU through
// the device platform first (NVIDIA), else Mesa's surfaceless platform (llvmpipe on a machine with no
// GPU), else a software device. Windows come from GLFW (viewer.h).
//
//   galaxy::HeadlessGl gl;          // throws GpuError with a clear message when EGL/GL 4.3 is missing
//   std::cout << gl.description();  // "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe ..."
#include "galaxy/core/error.h"

#include <string>

namespace galaxy {

/// No usable display, EGL or OpenGL 4.3+ (for compute-free fragment marching with SSBOs).
class GpuError : public Error {
public:
    using Error::Error;
};

class HeadlessGl {
public:
    HeadlessGl();
    ~HeadlessGl();
    HeadlessGl(const HeadlessGl&) = delete;
    HeadlessGl& operator=(const HeadlessGl&) = delete;
    std::string description() const { return mDescription; }

private:
    void* mDisplay = nullptr;
    void* mContext = nullptr;
    std::string mDescription;
};

/// Throws GpuError unless the current context is OpenGL 4.3 or newer. Returns "version, renderer".
std::string requireGl43();

} // namespace galaxy
