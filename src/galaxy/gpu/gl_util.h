#pragma once
// Small OpenGL helpers for the GPU module: program linking with readable logs, error checks, and a
// float render target. Need a current context.
#include <epoxy/gl.h>

#include <string>
#include <vector>

namespace galaxy {

/// Compiles and links a vertex + fragment program; throws GpuError with the driver's log.
GLuint linkProgram(const std::string& vertex, const std::string& fragment, const std::string& name);

/// Throws GpuError naming `what` if glGetError reports an error.
void checkGl(const char* what);

/// An RGBA32F colour target in a framebuffer.
class FloatTarget {
public:
    FloatTarget(int w, int h);
    ~FloatTarget();
    FloatTarget(const FloatTarget&) = delete;
    FloatTarget& operator=(const FloatTarget&) = delete;
    void bind() const;
    void resize(int w, int h);
    std::vector<float> read() const; ///< RGBA rows, bottom row first
    GLuint texture() const { return mTex; }
    int width() const { return mW; }
    int height() const { return mH; }

private:
    GLuint mFbo = 0, mTex = 0;
    int mW = 0, mH = 0;
};

} // namespace galaxy
