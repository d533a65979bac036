// The interactive viewer (see viewer.h for the controls).
#define GLFW_INCLUDE_NONE
#include "galaxy/gpu/viewer.h"

#include "galaxy/gpu/display_pass.h"
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gl_util.h"
#include "galaxy/gpu/gpu_renderer.h"
#include "galaxy/gpu/view_controller.h"

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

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

std::optional<ViewKey> viewKey(int k)
{
    switch (k) {
    case GLFW_KEY_ESCAPE: return ViewKey::Quit;
    case GLFW_KEY_LEFT_BRACKET: return ViewKey::StepDown;
    case GLFW_KEY_RIGHT_BRACKET: return ViewKey::StepUp;
    case GLFW_KEY_MINUS: return ViewKey::ExposureDown;
    case GLFW_KEY_EQUAL: return ViewKey::ExposureUp;
    case GLFW_KEY_F: return ViewKey::ToggleFly;
    case GLFW_KEY_C: return ViewKey::CycleCamera;
    case GLFW_KEY_R: return ViewKey::Reset;
    case GLFW_KEY_P: return ViewKey::Screenshot;
    default: return std::nullopt;
    }
}

using WindowPtr = std::unique_ptr<GLFWwindow, void (*)(GLFWwindow*)>;

WindowPtr openWindow(int width, int height)
{
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    WindowPtr window(glfwCreateWindow(width, height, "galaxyvdb view", nullptr, nullptr), glfwDestroyWindow);
    if (!window) throw GpuError("cannot open an OpenGL 4.3 window (" + gGlfwError + ")");
    glfwMakeContextCurrent(window.get());
    glfwSwapInterval(0);
    std::cerr << "galaxyvdb view: " << requireGl43() << "\n";
    return window;
}

// The window's loop: GLFW's events into the ViewController, its camera through the GPU renderer
// (progressive: quarter resolution while the camera moves) and the display pass to the screen.
class ViewerLoop {
public:
    ViewerLoop(GLFWwindow* win, const GalaxyVolume& vol, const ViewerOptions& opt)
        : mWin(win), mOpt(opt), mBounds(activeWorldBounds(vol)), mGpu(vol, opt.march, opt.max_gpu_bytes),
          mDisplay(opt.display), mView(opt.camera, mBounds, opt.march.step, opt.display.exposure_stops),
          mTarget(opt.camera.width, opt.camera.height)
    {
        glfwSetWindowUserPointer(win, this);
        glfwSetKeyCallback(win, [](GLFWwindow* w, int k, int, int action, int) {
            if (action == GLFW_PRESS) static_cast<ViewerLoop*>(glfwGetWindowUserPointer(w))->onKey(k);
        });
        glfwSetScrollCallback(win, [](GLFWwindow* w, double, double dy) {
            static_cast<ViewerLoop*>(glfwGetWindowUserPointer(w))->mView.scroll(dy);
        });
    }
    void run();

private:
    void onKey(int k);
    void pollHeldInput();
    void drawFrame(int fw, int fh, bool coarse);
    void screenshot();

    GLFWwindow* mWin;
    const ViewerOptions& mOpt;
    Bounds mBounds;
    GpuRenderer mGpu;
    DisplayPass mDisplay;
    ViewController mView;
    FloatTarget mTarget;
    double mLastInput = -1.0, mLastX = 0.0, mLastY = 0.0;
    int mFullFrames = 0;
};

void ViewerLoop::onKey(int k)
{
    const std::optional<ViewKey> key = viewKey(k);
    if (!key) return;
    const ViewController::Action a = mView.key(*key);
    if (a == ViewController::Action::Quit) glfwSetWindowShouldClose(mWin, GLFW_TRUE);
    if (a == ViewController::Action::Screenshot) screenshot();
}

// Held keys (fly) and the left-button drag, polled once a frame.
void ViewerLoop::pollHeldInput()
{
    const auto held = [&](int k) { return glfwGetKey(mWin, k) == GLFW_PRESS; };
    mView.fly({.forward = held(GLFW_KEY_W), .back = held(GLFW_KEY_S), .right = held(GLFW_KEY_D), .left = held(GLFW_KEY_A),
               .up = held(GLFW_KEY_E), .down = held(GLFW_KEY_Q)});
    double mx = 0.0, my = 0.0;
    glfwGetCursorPos(mWin, &mx, &my);
    if (glfwGetMouseButton(mWin, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) mView.drag(mx - mLastX, my - mLastY);
    mLastX = mx;
    mLastY = my;
}

void ViewerLoop::screenshot()
{
    const std::string path = freeScreenshotPath(mOpt.screenshot);
    CameraSpec s = mView.camera();
    glfwGetFramebufferSize(mWin, &s.width, &s.height);
    const Camera cam(s, mBounds);
    writeExr(path, mGpu.render(cam), false, {{"camera", cam.describe()}, {"renderer", "galaxyvdb view (GLSL)"}});
    std::cerr << "galaxyvdb view: screenshot " << path << "\n";
}

void ViewerLoop::drawFrame(int fw, int fh, bool coarse)
{
    const int scale = coarse ? 4 : 1;
    CameraSpec s = mView.camera();
    s.width = fw;
    s.height = fh;
    const int tw = std::max(1, fw / scale), th = std::max(1, fh / scale);
    mTarget.resize(tw, th);
    mTarget.bind();
    const auto t0 = std::chrono::steady_clock::now();
    mGpu.draw(Camera(s, mBounds), tw, th, float(fw) / float(tw));
    glFinish();
    const double frameMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!coarse) ++mFullFrames;
    if (mOpt.exit_after_frames > 0 && !coarse)
        std::cerr << "galaxyvdb view: frame " << mFullFrames << ": " << fw << "x" << fh << " in " << frameMs << " ms\n";
    char title[256];
    std::snprintf(title, sizeof title, "galaxyvdb view - %s %.1f ms (%.0f fps) - step %.3g - exposure %+.1f%s",
                  cameraTypeName(s.type).c_str(), frameMs, 1000.0 / std::max(frameMs, 1e-3), mGpu.step(), mView.exposure(),
                  coarse ? " - coarse" : "");
    glfwSetWindowTitle(mWin, title);
}

void ViewerLoop::run()
{
    bool dirty = true, coarse = false;
    while (!glfwWindowShouldClose(mWin)) {
        glfwPollEvents();
        const double now = glfwGetTime();
        pollHeldInput();
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(mWin, &fw, &fh);
        if (fw > 0 && fh > 0 && (fw != mTarget.width() || fh != mTarget.height())) {
            mTarget.resize(fw, fh);
            dirty = true, mLastInput = now;
        }
        if (mView.takeChanged()) {
            mGpu.setStep(mView.step());
            dirty = true, mLastInput = now;
        }
        const bool moving = mLastInput >= 0.0 && now - mLastInput < 0.2;
        // --exit-after-frames: keep drawing full frames until the count is reached (a resting camera
        // would otherwise draw one frame and then only wait for events, never reaching the count).
        if (mOpt.exit_after_frames > 0 && !moving) dirty = true;
        if (dirty || (coarse && !moving)) {
            coarse = moving;
            drawFrame(fw, fh, coarse);
            dirty = false;
        }
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        mDisplay.draw(mTarget.texture(), fw, fh, mView.exposure());
        glfwSwapBuffers(mWin);
        if (mOpt.exit_after_frames > 0 && mFullFrames >= mOpt.exit_after_frames) {
            screenshot();
            break;
        }
        if (!dirty && !coarse) glfwWaitEventsTimeout(0.05);
    }
}

} // namespace

void runViewer(const GalaxyVolume& vol, const ViewerOptions& opt)
{
    GlfwSession glfw;
    // Owned here so that it outlives (is destroyed after) the loop's GL objects, which need its context.
    const WindowPtr window = openWindow(opt.camera.width, opt.camera.height);
    ViewerLoop(window.get(), vol, opt).run();
}

} // namespace galaxy
