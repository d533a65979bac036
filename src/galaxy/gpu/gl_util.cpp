#include "galaxy/gpu/gl_util.h"

#include "galaxy/gpu/gl_context.h"

#include <sstream>

namespace galaxy {

namespace {
GLuint compile(GLenum type, const std::string& src, const std::string& name)
{
    GLuint s = glCreateShader(type);
    const char* p = src.c_str();
    glShaderSource(s, 1, &p, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        GLint n = 0;
        glGetShaderiv(s, GL_INFO_LOG_LENGTH, &n);
        std::string log(size_t(std::max(n, 1)), '\0');
        glGetShaderInfoLog(s, n, nullptr, log.data());
        glDeleteShader(s);
        throw GpuError("the " + name + (type == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                       " shader does not compile on this driver: " + log);
    }
    return s;
}
} // namespace

GLuint linkProgram(const std::string& vertex, const std::string& fragment, const std::string& name)
{
    const GLuint vs = compile(GL_VERTEX_SHADER, vertex, name), fs = compile(GL_FRAGMENT_SHADER, fragment, name);
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint n = 0;
        glGetProgramiv(p, GL_INFO_LOG_LENGTH, &n);
        std::string log(size_t(std::max(n, 1)), '\0');
        glGetProgramInfoLog(p, n, nullptr, log.data());
        glDeleteProgram(p);
        throw GpuError("the " + name + " program does not link: " + log);
    }
    return p;
}

void checkGl(const char* what)
{
    const GLenum e = glGetError();
    if (e == GL_NO_ERROR) return;
    std::ostringstream os;
    os << "OpenGL error 0x" << std::hex << e << " while " << what;
    if (e == GL_OUT_OF_MEMORY) os << " (out of GPU memory)";
    throw GpuError(os.str());
}

FloatTarget::FloatTarget(int w, int h)
{
    glGenFramebuffers(1, &mFbo);
    glGenTextures(1, &mTex);
    resize(w, h);
}

FloatTarget::~FloatTarget()
{
    glDeleteFramebuffers(1, &mFbo);
    glDeleteTextures(1, &mTex);
}

void FloatTarget::resize(int w, int h)
{
    mW = w;
    mH = h;
    glBindTexture(GL_TEXTURE_2D, mTex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindFramebuffer(GL_FRAMEBUFFER, mFbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, mTex, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        throw GpuError("cannot create a " + std::to_string(w) + "x" + std::to_string(h) + " float render target");
    }
    checkGl("creating a render target");
}

void FloatTarget::bind() const { glBindFramebuffer(GL_FRAMEBUFFER, mFbo); }

std::vector<float> FloatTarget::read() const
{
    std::vector<float> px(size_t(mW) * mH * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, mFbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, mW, mH, GL_RGBA, GL_FLOAT, px.data());
    checkGl("reading the frame back");
    return px;
}

} // namespace galaxy
