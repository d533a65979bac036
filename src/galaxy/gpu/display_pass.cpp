#include "galaxy/gpu/display_pass.h"

#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gl_util.h"
#include "galaxy/gpu/shader_text.h"
#include "galaxy/image/ocio_util.h"

#include <epoxy/gl.h>

#include <cmath>
#include <functional>
#include <vector>

namespace OCIO = OCIO_NAMESPACE;

namespace galaxy {

struct DisplayPass::Impl {
    GLuint program = 0, vao = 0;
    std::vector<GLuint> textures;                            // OCIO LUTs
    std::vector<std::pair<GLenum, GLint>> textureUnits;      // target, unit
    std::vector<std::function<void()>> uniforms;             // OCIO uniform setters
    ~Impl()
    {
        glDeleteProgram(program);
        glDeleteVertexArrays(1, &vao);
        if (!textures.empty()) glDeleteTextures(GLsizei(textures.size()), textures.data());
    }
};

namespace {

using TextureUnits = std::vector<std::pair<GLenum, GLint>>; // target, unit

// A bound LUT texture with OCIO's interpolation, clamped at the edges.
GLuint newLut(GLenum target, OCIO::Interpolation interp)
{
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(target, t);
    const GLint f = interp == OCIO::INTERP_NEAREST ? GL_NEAREST : GL_LINEAR;
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER, f);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, f);
    glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (target == GL_TEXTURE_3D) glTexParameteri(target, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    return t;
}

// OCIO's LUT textures (3D, then 1D/2D) from unit 1 up (OCIO's ociodisplay example does the same).
void addLuts(GLuint program, const OCIO::GpuShaderDescRcPtr& desc, std::vector<GLuint>& textures, TextureUnits& units)
{
    GLint unit = 1;
    for (unsigned i = 0; i < desc->getNum3DTextures(); ++i, ++unit) {
        const char *tex = nullptr, *sampler = nullptr;
        unsigned edge = 0;
        OCIO::Interpolation interp = OCIO::INTERP_LINEAR;
        desc->get3DTexture(i, tex, sampler, edge, interp);
        const float* values = nullptr;
        desc->get3DTextureValues(i, values);
        textures.push_back(newLut(GL_TEXTURE_3D, interp));
        glTexImage3D(GL_TEXTURE_3D, 0, GL_RGB32F, GLsizei(edge), GLsizei(edge), GLsizei(edge), 0, GL_RGB, GL_FLOAT, values);
        glUniform1i(glGetUniformLocation(program, sampler), unit);
        units.push_back({GL_TEXTURE_3D, unit});
    }
    for (unsigned i = 0; i < desc->getNumTextures(); ++i, ++unit) {
        const char *tex = nullptr, *sampler = nullptr;
        unsigned w = 0, h = 0;
        OCIO::GpuShaderDesc::TextureType channel = OCIO::GpuShaderDesc::TEXTURE_RGB_CHANNEL;
        OCIO::Interpolation interp = OCIO::INTERP_LINEAR;
        desc->getTexture(i, tex, sampler, w, h, channel, interp);
        const float* values = nullptr;
        desc->getTextureValues(i, values);
        const bool red = channel == OCIO::GpuShaderDesc::TEXTURE_RED_CHANNEL;
        const GLenum target = h > 1 ? GL_TEXTURE_2D : GL_TEXTURE_1D;
        textures.push_back(newLut(target, interp));
        if (target == GL_TEXTURE_2D) {
            glTexImage2D(target, 0, red ? GL_R32F : GL_RGB32F, GLsizei(w), GLsizei(h), 0, red ? GL_RED : GL_RGB, GL_FLOAT, values);
        } else {
            glTexImage1D(target, 0, red ? GL_R32F : GL_RGB32F, GLsizei(w), 0, red ? GL_RED : GL_RGB, GL_FLOAT, values);
        }
        glUniform1i(glGetUniformLocation(program, sampler), unit);
        units.push_back({target, unit});
    }
}

// Setters for OCIO's uniforms (dynamic properties such as exposure in some configs), run before each draw.
void addUniforms(GLuint program, const OCIO::GpuShaderDescRcPtr& desc, std::vector<std::function<void()>>& uniforms)
{
    for (unsigned i = 0; i < desc->getNumUniforms(); ++i) {
        OCIO::GpuShaderDesc::UniformData data;
        const char* name = desc->getUniform(i, data);
        const GLint loc = glGetUniformLocation(program, name);
        if (loc < 0) continue;
        switch (data.m_type) {
        case OCIO::UNIFORM_DOUBLE: uniforms.push_back([loc, g = data.m_getDouble] { glUniform1f(loc, float(g())); }); break;
        case OCIO::UNIFORM_BOOL: uniforms.push_back([loc, g = data.m_getBool] { glUniform1i(loc, g() ? 1 : 0); }); break;
        case OCIO::UNIFORM_FLOAT3:
            uniforms.push_back([loc, g = data.m_getFloat3] { const auto v = g(); glUniform3f(loc, v[0], v[1], v[2]); });
            break;
        case OCIO::UNIFORM_VECTOR_FLOAT:
            uniforms.push_back([loc, d = data.m_vectorFloat] { glUniform1fv(loc, GLsizei(d.m_getSize()), d.m_getVector()); });
            break;
        case OCIO::UNIFORM_VECTOR_INT:
            uniforms.push_back([loc, d = data.m_vectorInt] { glUniform1iv(loc, GLsizei(d.m_getSize()), d.m_getVector()); });
            break;
        default: throw GpuError(std::string("unsupported OCIO uniform type for '") + name + "'");
        }
    }
}

} // namespace

DisplayPass::DisplayPass(const DisplayOptions& opt) : mImpl(std::make_unique<Impl>())
{
    Impl& im = *mImpl;
    OCIO::ConstProcessorRcPtr proc = displayProcessor(opt);
    OCIO::GpuShaderDescRcPtr desc = OCIO::GpuShaderDesc::CreateShaderDesc();
    desc->setLanguage(OCIO::GPU_LANGUAGE_GLSL_4_0);
    desc->setFunctionName("OCIODisplay");
    desc->setResourcePrefix("ocio_");
    proc->getDefaultGPUProcessor()->extractGpuShaderInfo(desc);
    const std::string frag = std::string("#version 450\n") + desc->getShaderText() + "\n" + shader_text::kDisplayFrag;
    im.program = linkProgram(shader_text::kFullscreenVert, frag, "display");
    glGenVertexArrays(1, &im.vao);
    glUseProgram(im.program);
    glUniform1i(glGetUniformLocation(im.program, "u_linear"), 0);
    addLuts(im.program, desc, im.textures, im.textureUnits);
    addUniforms(im.program, desc, im.uniforms);
    checkGl("building the OpenColorIO display shader");
}

DisplayPass::~DisplayPass() = default;

void DisplayPass::draw(unsigned linearTexture, int w, int h, double exposureStops)
{
    Impl& im = *mImpl;
    glViewport(0, 0, w, h);
    glUseProgram(im.program);
    for (auto& u : im.uniforms) u();
    for (size_t i = 0; i < im.textures.size(); ++i) {
        glActiveTexture(GL_TEXTURE0 + GLenum(im.textureUnits[i].second));
        glBindTexture(im.textureUnits[i].first, im.textures[i]);
    }
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, linearTexture);
    glUniform2f(glGetUniformLocation(im.program, "u_viewport"), float(w), float(h));
    glUniform1f(glGetUniformLocation(im.program, "u_gain"), float(std::exp2(exposureStops)));
    glBindVertexArray(im.vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    checkGl("applying the display transform");
}

ImageRGB DisplayPass::apply(const ImageRGB& linear, double exposureStops)
{
    const int W = linear.width, H = linear.height;
    std::vector<float> rgba(size_t(W) * H * 4, 1.0f);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < 3; ++c) rgba[(size_t(H - 1 - y) * W + x) * 4 + c] = linear.pixel(x, y)[c];
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, W, H, 0, GL_RGBA, GL_FLOAT, rgba.data());
    FloatTarget out(W, H);
    out.bind();
    draw(tex, W, H, exposureStops);
    glDeleteTextures(1, &tex);
    const std::vector<float> px = out.read();
    ImageRGB img(W, H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < 3; ++c) img.pixel(x, y)[c] = px[(size_t(H - 1 - y) * W + x) * 4 + c];
    return img;
}

} // namespace galaxy
