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
    GLuint program = 0, vao = 0, ssbo = 0, ubo = 0, frameUbo = 0, ptable = 0;
    std::size_t bytes = 0;
    NanoBuffer nano;
    openvdb::Mat4d worldToIndex;

    ~Impl()
    {
        glDeleteProgram(program);
        glDeleteVertexArrays(1, &vao);
        glDeleteBuffers(1, &ssbo);
        glDeleteBuffers(1, &ubo);
        glDeleteBuffers(1, &frameUbo);
        glDeleteTextures(1, &ptable);
    }
};

// The C++ mirror of march.glsl's FrameBlock (std140): the camera block of shaders/camera.glsl.h in
// float, then GxMarch.
struct GpuRenderer::FrameBlock {
    glm::vec4 camera[5];
    float world_to_index[16]; // column-major, as a GLSL mat4
    glm::vec4 box_min_step, box_max_tmin;
    glm::uvec4 grids;
    glm::vec4 pixel_scale;
};
static_assert(sizeof(GpuRenderer::FrameBlock) == 208, "FrameBlock must match march.glsl's std140 layout");

std::string marchFragmentSource()
{
    return std::string(shader_text::kPrelude) + shader_text::kPNanoVDB + "\n" + shader_text::kPTable + "\n" +
           shader_text::kModel + "\n" + shader_text::kCamera + "\n" + shader_text::kMarch;
}

GpuRenderer::GpuRenderer(const GalaxyVolume& vol, const MarchSettings& settings, std::size_t maxStorageBytes)
    : mImpl(std::make_unique<Impl>())
{
    settings.validate();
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
    glGenBuffers(1, &im.frameUbo);
    glBindBuffer(GL_UNIFORM_BUFFER, im.frameUbo);
    glBufferData(GL_UNIFORM_BUFFER, sizeof(FrameBlock), nullptr, GL_DYNAMIC_DRAW);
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
    MarchSettings s = mImpl->settings;
    s.step = step;
    s.validate();
    mImpl->settings = s;
}
double GpuRenderer::step() const { return mImpl->settings.step; }
std::size_t GpuRenderer::gpuBytes() const { return mImpl->bytes; }

GpuRenderer::FrameBlock GpuRenderer::frameBlock(const Camera& cam, float scale) const
{
    const Impl& im = *mImpl;
    FrameBlock b{};
    const gxc::GxCamera& c = cam.gxCamera();
    const glm::dvec4 rows[5] = {c.position_type, c.right_fov, c.up_width, c.back_height, c.size};
    for (int i = 0; i < 5; ++i) b.camera[i] = glm::vec4(rows[i]);
    for (int i = 0; i < 16; ++i) b.world_to_index[i] = float(im.worldToIndex.asPointer()[i]); // row-vector = column-major
    const openvdb::CoordBBox& box = im.nano.march_box;
    b.box_min_step = glm::vec4(box.min().x(), box.min().y(), box.min().z(), float(im.settings.step));
    b.box_max_tmin = glm::vec4(box.max().x(), box.max().y(), box.max().z(), float(im.settings.t_min));
    b.grids = glm::uvec4(im.nano.density_offset, im.nano.illumination_offset, im.nano.star_color_offset,
                         im.nano.has_star_color ? (im.nano.star_color_plane ? 2u : 1u) : 0u);
    b.pixel_scale = glm::vec4(scale, scale, 0.0f, 0.0f);
    return b;
}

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
    const FrameBlock block = frameBlock(cam, scale);
    glBindBuffer(GL_UNIFORM_BUFFER, im.frameUbo);
    glBufferSubData(GL_UNIFORM_BUFFER, 0, sizeof(FrameBlock), &block);
    glBindBufferBase(GL_UNIFORM_BUFFER, 1, im.frameUbo);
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
            for (int c = 0; c < 3; ++c) img.pixel(x, y)[c] = row[x * 4 + c];
    }
    return img;
}

} // namespace galaxy
