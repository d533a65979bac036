#pragma once
// The display transform on the GPU: exposure in scene-linear, then OpenColorIO's generated GLSL for
// the chosen display and view (with its LUT textures and uniforms). No hard-coded gamma.
#include "galaxy/image/image_io.h"

#include <memory>

namespace galaxy {

class DisplayPass {
public:
    /// Builds the OCIO shader for `opt` (display, view, config). Needs a current GL 4.3 context.
    explicit DisplayPass(const DisplayOptions& opt);
    ~DisplayPass();
    DisplayPass(const DisplayPass&) = delete;
    DisplayPass& operator=(const DisplayPass&) = delete;

    /// Draws `linearTexture` (RGBA float, any size: bilinear) into the bound framebuffer (w x h).
    void draw(unsigned linearTexture, int w, int h, double exposureStops);

    /// For tests: display-transforms a linear image on the GPU and reads it back (RGB, row 0 top).
    ImageRGB apply(const ImageRGB& linear, double exposureStops);

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

} // namespace galaxy
