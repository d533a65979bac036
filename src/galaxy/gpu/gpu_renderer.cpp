// The GLSL ray-marcher: program assembly, uploads (NanoVDB buffer, P table, model block), drawing.
#include "galaxy/gpu/gpu_renderer.h"

#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/nano_grids.h"
#include "galaxy/gpu/shader_text.h"
#include "galaxy/gpu/gl_util.h"

#include <epoxy/gl.h>

#include <chrono>
#include <cmath>
#include <sstream>

namespace galaxy {

struct GpuRenderer::Impl {
    MarchSettings settings;
    gx::GxModel model;
    GLuint program = 0, vao = 0, ssbo = 0, ubo = 0, ptable = 0;
    std::size_t bytes = 0;
    NanoBuffer nano;
    openvdb::Mat4d worldToIndex;

    ~Impl()
    {
        glDeleteProgram(program);
        glDeleteVertexArrays(1, &vao);
        glDeleteBuffers(1, &ssbo);
        glDeleteBuffers(1, &ubo);
        glDeleteTextures(1, &ptable);
    }
};

std::string marchFragmentSource()
{
    return std::string(shader_text::kPrelude) + shader_text::kPNanoVDB + "\n" + shader_text::kPTable + "\n" +
           shader_text::kModel + "\n" + shader_text::kMarch;
}

GpuRenderer::GpuRenderer(const GalaxyVolume& vol, const MarchSettings& settings, std::size_t maxStorageBytes)
    : mImpl(std::make_unique<Impl>())
{
    if (!(settings.step > 0.0) || !std::isfinite(settings.step)) throw InputError("step must be a positive number of voxels");
    if (!(settings.t_min >= 0.0 && settings.t_min < 1.0)) throw InputError("t_min must be in [0, 1)");
    vol.model.validate();
    Impl& im = *mImpl;
    im.settings = settings;
    im.model = vol.model.gxModel(vol.voxelSize());
    im.worldToIndex = vol.density->transform().baseMap()->getAffineMap()->getMat4().inverse();

    // Sparse grids in one storage buffer, checked against the device's limit.
    im.nano = buildNanoBuffer(vol);
    im.bytes = im.nano.words.size() * 4;
    GLint64 deviceBlock = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &deviceBlock);
    GLint64 maxBlock = deviceBlock;
    if (maxStorageBytes > 0) maxBlock = std::min<GLint64>(maxBlock, GLint64(maxStorageBytes));
    if (GLint64(im.bytes) > maxBlock) {
        std::ostringstream os;
        os << "the grids need " << im.bytes << " bytes on the GPU, more than the shader storage block limit of "
           << maxBlock << " bytes";
        if (maxBlock < deviceBlock) os << " (lowered from the device's " << deviceBlock << ")";
        os << "; reduce the resolution or render on the CPU (galaxyvdb render)";
        throw GpuError(os.str());
    }

    im.program = linkProgram(shader_text::kFullscreenVert, marchFragmentSource(), "march");
    glGenVertexArrays(1, &im.vao);
    glGenBuffers(1, &im.ssbo);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, im.ssbo);
    std::vector<std::uint32_t> one(8, 0u); // an empty volume still binds a (tiny) buffer
    const auto& words = im.nano.words.empty() ? one : im.nano.words;
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(words.size() * 4), words.data(), GL_STATIC_DRAW);
    if (glGetError() == GL_OUT_OF_MEMORY) throw GpuError("out of GPU memory uploading " + std::to_string(im.bytes) + " bytes of grids");
    glGenBuffers(1, &im.ubo);
    glBindBuffer(GL_UNIFORM_BUFFER, im.ubo);
    glBufferData(GL_UNIFORM_BUFFER, sizeof(gx::GxModel), &im.model, GL_STATIC_DRAW);
    glGenTextures(1, &im.ptable);
    glBindTexture(GL_TEXTURE_1D, im.ptable);
    glTexImage1D(GL_TEXTURE_1D, 0, GL_R32F, GLsizei(vol.model.p_table.P.size()), 0, GL_RED, GL_FLOAT,
                 vol.model.p_table.P.data());
    glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    checkGl("uploading the volume");
}

GpuRenderer::~GpuRenderer() = default;

void GpuRenderer::setStep(double step)
{
    if (!(step > 0.0)) throw InputError("step must be positive");
    mImpl->settings.step = step;
}
double GpuRenderer::step() const { return mImpl->settings.step; }
std::size_t GpuRenderer::gpuBytes() const { return mImpl->bytes; }

void GpuRenderer::draw(const Camera& cam, int w, int h, float scale)
{
    Impl& im = *mImpl;
    glViewport(0, 0, w, h);
    if (im.nano.empty) {
        glClearColor(0, 0, 0, 1);
        glClear(GL_COLOR_BUFFER_BIT);
        return;
    }
    const GLuint p = im.program;
    glUseProgram(p);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, im.ssbo);
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, im.ubo);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_1D, im.ptable);
    const CameraSpec& s = cam.spec();
    auto v3 = [&](const char* n, const glm::dvec3& v) { glUniform3f(glGetUniformLocation(p, n), float(v.x), float(v.y), float(v.z)); };
    glUniform1i(glGetUniformLocation(p, "u_camera_type"), int(s.type));
    glUniform2f(glGetUniformLocation(p, "u_size"), float(s.width), float(s.height));
    glUniform2f(glGetUniformLocation(p, "u_pixel_scale"), scale, scale);
    v3("u_cam_pos", cam.position());
    v3("u_cam_right", cam.right());
    v3("u_cam_up", cam.up());
    v3("u_cam_back", -cam.forward());
    glUniform2f(glGetUniformLocation(p, "u_ortho_extent"), float(cam.orthoWidth()), float(cam.orthoHeight()));
    glUniform1f(glGetUniformLocation(p, "u_fov"), float(cam.fovRadians()));
    float m[16];
    for (int i = 0; i < 16; ++i) m[i] = float(im.worldToIndex.asPointer()[i]); // row-vector matrix = GLSL column-major
    glUniformMatrix4fv(glGetUniformLocation(p, "u_world_to_index"), 1, GL_FALSE, m);
    const openvdb::CoordBBox& b = im.nano.march_box;
    glUniform3f(glGetUniformLocation(p, "u_box_min"), float(b.min().x()), float(b.min().y()), float(b.min().z()));
    glUniform3f(glGetUniformLocation(p, "u_box_max"), float(b.max().x()), float(b.max().y()), float(b.max().z()));
    glUniform1f(glGetUniformLocation(p, "u_step"), float(im.settings.step));
    glUniform1f(glGetUniformLocation(p, "u_t_min"), float(im.settings.t_min));
    glUniform1ui(glGetUniformLocation(p, "u_density_addr"), im.nano.density_offset);
    glUniform1ui(glGetUniformLocation(p, "u_illum_addr"), im.nano.illumination_offset);
    glUniform1ui(glGetUniformLocation(p, "u_color_addr"), im.nano.star_color_offset);
    glUniform1i(glGetUniformLocation(p, "u_has_color"), im.nano.has_star_color ? 1 : 0);
    glBindVertexArray(im.vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    checkGl("ray marching");
}

std::vector<double> GpuRenderer::timeFrames(const Camera& cam, int n)
{
    const int W = cam.spec().width, H = cam.spec().height;
    FloatTarget target(W, H);
    target.bind();
    glFinish();
    std::vector<double> ms;
    for (int i = 0; i < n; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        draw(cam, W, H, 1.0f);
        glFinish();
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return ms;
}

ImageRGB GpuRenderer::render(const Camera& cam)
{
    const int W = cam.spec().width, H = cam.spec().height;
    FloatTarget target(W, H);
    target.bind();
    draw(cam, W, H, 1.0f);
    std::vector<float> rgba = target.read();
    ImageRGB img(W, H);
    for (int y = 0; y < H; ++y) {
        const float* row = &rgba[size_t(H - 1 - y) * W * 4]; // GL row 0 is the bottom
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = row[x * 4 + c];
    }
    return img;
}

} // namespace galaxy
