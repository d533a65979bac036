// The interactive viewer (see viewer.h for the controls).
#define GLFW_INCLUDE_NONE
#include "galaxy/gpu/viewer.h"

#include "galaxy/gpu/display_pass.h"
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gl_util.h"
#include "galaxy/gpu/gpu_renderer.h"

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>
#include <glm/geometric.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>

namespace galaxy {

namespace {

std::string gGlfwError;
void onGlfwError(int, const char* msg) { gGlfwError = msg ? msg : ""; }

struct GlfwSession {
    GlfwSession()
    {
        glfwSetErrorCallback(onGlfwError);
        if (!glfwInit()) throw GpuError("no display to open a window on (" + gGlfwError + "); use --headless -o OUT.exr");
    }
    ~GlfwSession() { glfwTerminate(); }
};

// Orbit: inclination/azimuth/distance about the centre. Fly: a free position with yaw and pitch.
struct ViewState {
    CameraSpec spec;
    bool fly = false;
    glm::dvec3 pos{0.0};
    double yaw = 0.0, pitch = 0.0, speed = 1.0;
    double exposure = 0.0;

    glm::dvec3 flyForward() const
    {
        return {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)};
    }
    CameraSpec camera() const
    {
        CameraSpec s = spec;
        if (fly && s.type != CameraType::Ortho) {
            s.explicit_pose = true;
            s.position = pos;
            s.look_at = pos + flyForward();
            s.up_hint = {0, 0, 1};
        }
        return s;
    }
};

std::string freeScreenshotPath(const std::string& base)
{
    namespace fs = std::filesystem;
    if (!fs::exists(base)) return base;
    const fs::path p(base);
    for (int i = 1;; ++i) {
        const fs::path c = p.parent_path() / (p.stem().string() + "_" + std::to_string(i) + p.extension().string());
        if (!fs::exists(c)) return c.string();
    }
}

} // namespace

void runViewer(const GalaxyVolume& vol, const ViewerOptions& opt)
{
    GlfwSession glfw;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    // Owned here so that it outlives (is destroyed after) the GL objects below, which need its context.
    const std::unique_ptr<GLFWwindow, void (*)(GLFWwindow*)> window(
        glfwCreateWindow(opt.camera.width, opt.camera.height, "galaxyvdb view", nullptr, nullptr), glfwDestroyWindow);
    GLFWwindow* win = window.get();
    if (!win) throw GpuError("cannot open an OpenGL 4.3 window (" + gGlfwError + ")");
    glfwMakeContextCurrent(win);
    glfwSwapInterval(0);
    std::cerr << "galaxyvdb view: " << requireGl43() << "\n";

    const Bounds bounds = activeWorldBounds(vol);
    GpuRenderer gpu(vol, opt.march, opt.max_gpu_bytes);
    DisplayPass display(opt.display);
    ViewState view;
    view.spec = opt.camera;
    view.exposure = opt.display.exposure_stops;
    const ViewState initial = view;
    FloatTarget target(opt.camera.width, opt.camera.height);

    bool dirty = true, coarse = false;
    double lastInput = -1.0, lastX = 0.0, lastY = 0.0, frameMs = 0.0;
    int fullFrames = 0;
    auto touch = [&] { dirty = true; lastInput = glfwGetTime(); };
    auto enterFly = [&] {
        const Camera c(view.camera(), bounds);
        view.pos = c.position();
        const glm::dvec3 f = c.forward();
        view.yaw = std::atan2(f.y, f.x);
        view.pitch = std::asin(std::clamp(f.z, -1.0, 1.0));
        view.speed = 0.01 * glm::length(glm::dvec3(bounds.size().x(), bounds.size().y(), bounds.size().z()));
    };
    auto screenshot = [&] {
        const std::string path = freeScreenshotPath(opt.screenshot);
        CameraSpec s = view.camera();
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(win, &fw, &fh);
        s.width = fw;
        s.height = fh;
        const ImageRGB img = gpu.render(Camera(s, bounds));
        writeExr(path, img, false, {{"camera", Camera(s, bounds).describe()}, {"renderer", "galaxyvdb view (GLSL)"}});
        std::cerr << "galaxyvdb view: screenshot " << path << "\n";
    };

    struct Callbacks {
        std::function<void(int)> key;
        std::function<void(double)> scroll;
    } cb;
    cb.key = [&](int k) {
        switch (k) {
        case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(win, GLFW_TRUE); break;
        case GLFW_KEY_LEFT_BRACKET: gpu.setStep(std::max(0.0625, gpu.step() / 2)); touch(); break;
        case GLFW_KEY_RIGHT_BRACKET: gpu.setStep(std::min(16.0, gpu.step() * 2)); touch(); break;
        case GLFW_KEY_MINUS: view.exposure -= 1.0; break;
        case GLFW_KEY_EQUAL: view.exposure += 1.0; break;
        case GLFW_KEY_F:
            if (!view.fly) enterFly();
            view.fly = !view.fly;
            if (view.fly && view.spec.type == CameraType::Ortho) view.spec.type = CameraType::Perspective;
            touch();
            break;
        case GLFW_KEY_C:
            view.spec.type = view.spec.type == CameraType::Perspective ? CameraType::Fisheye
                             : view.spec.type == CameraType::Fisheye   ? CameraType::Ortho
                                                                        : CameraType::Perspective;
            if (view.spec.type == CameraType::Ortho) view.fly = false;
            touch();
            break;
        case GLFW_KEY_R: view = initial; gpu.setStep(opt.march.step); touch(); break;
        case GLFW_KEY_P: screenshot(); break;
        default: break;
        }
    };
    cb.scroll = [&](double dy) {
        if (view.fly) {
            view.speed *= std::pow(1.25, dy);
            return;
        }
        if (view.spec.distance < 0.0) {
            const Camera c(view.camera(), bounds);
            const openvdb::Vec3d ctr = bounds.center();
            view.spec.distance = glm::length(c.position() - glm::dvec3(ctr.x(), ctr.y(), ctr.z()));
        }
        view.spec.distance *= std::pow(0.9, dy);
        touch();
    };
    glfwSetWindowUserPointer(win, &cb);
    glfwSetKeyCallback(win, [](GLFWwindow* w, int k, int, int action, int) {
        if (action == GLFW_PRESS) static_cast<Callbacks*>(glfwGetWindowUserPointer(w))->key(k);
    });
    glfwSetScrollCallback(win, [](GLFWwindow* w, double, double dy) {
        static_cast<Callbacks*>(glfwGetWindowUserPointer(w))->scroll(dy);
    });

    while (!glfwWindowShouldClose(win)) {
        glfwPollEvents();
        const double now = glfwGetTime();
        // Keyboard
        auto key = [&](int k) { return glfwGetKey(win, k) == GLFW_PRESS; };
        if (view.fly) {
            const glm::dvec3 f = view.flyForward(), r = glm::normalize(glm::cross(f, glm::dvec3(0, 0, 1)));
            glm::dvec3 move(0.0);
            if (key(GLFW_KEY_W)) move += f;
            if (key(GLFW_KEY_S)) move -= f;
            if (key(GLFW_KEY_D)) move += r;
            if (key(GLFW_KEY_A)) move -= r;
            if (key(GLFW_KEY_E)) move += glm::dvec3(0, 0, 1);
            if (key(GLFW_KEY_Q)) move -= glm::dvec3(0, 0, 1);
            if (glm::length(move) > 0.0) {
                view.pos += move * view.speed;
                touch();
            }
        }
        // Mouse: drag to orbit / look
        double mx = 0.0, my = 0.0;
        glfwGetCursorPos(win, &mx, &my);
        if (glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS && (mx != lastX || my != lastY)) {
            const double dx = mx - lastX, dy = my - lastY;
            if (view.fly) {
                view.yaw -= 0.005 * dx;
                view.pitch = std::clamp(view.pitch - 0.005 * dy, -1.55, 1.55);
            } else {
                view.spec.azimuth_deg -= 0.3 * dx;
                view.spec.inclination_deg = std::clamp(view.spec.inclination_deg - 0.3 * dy, -180.0, 180.0);
            }
            touch();
        }
        lastX = mx;
        lastY = my;

        int fw = 0, fh = 0;
        glfwGetFramebufferSize(win, &fw, &fh);
        if (fw > 0 && fh > 0 && (fw != target.width() || fh != target.height())) {
            target.resize(fw, fh);
            touch();
        }
        const bool moving = lastInput >= 0.0 && now - lastInput < 0.2;
        // --exit-after-frames: keep drawing full frames until the count is reached (a resting camera
        // would otherwise draw one frame and then only wait for events, never reaching the count).
        if (opt.exit_after_frames > 0 && !moving) dirty = true;
        if (dirty || (coarse && !moving)) {
            // Progressive refinement: quarter resolution while the camera moves.
            coarse = moving;
            const int scale = coarse ? 4 : 1;
            CameraSpec s = view.camera();
            s.width = fw;
            s.height = fh;
            const int tw = std::max(1, fw / scale), th = std::max(1, fh / scale);
            target.resize(tw, th);
            target.bind();
            const auto t0 = std::chrono::steady_clock::now();
            gpu.draw(Camera(s, bounds), tw, th, float(fw) / float(tw));
            glFinish();
            frameMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            dirty = false;
            if (!coarse) ++fullFrames;
            if (opt.exit_after_frames > 0 && !coarse)
                std::cerr << "galaxyvdb view: frame " << fullFrames << ": " << fw << "x" << fh << " in " << frameMs << " ms\n";
            char title[256];
            std::snprintf(title, sizeof title, "galaxyvdb view - %s %.1f ms (%.0f fps) - step %.3g - exposure %+.1f%s",
                          cameraTypeName(s.type).c_str(), frameMs, 1000.0 / std::max(frameMs, 1e-3), gpu.step(),
                          view.exposure, coarse ? " - coarse" : "");
            glfwSetWindowTitle(win, title);
        }
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        display.draw(target.texture(), fw, fh, view.exposure);
        glfwSwapBuffers(win);
        if (opt.exit_after_frames > 0 && fullFrames >= opt.exit_after_frames) {
            screenshot();
            break;
        }
        if (!dirty && !coarse) glfwWaitEventsTimeout(0.05);
    }
}

} // namespace galaxy
