#pragma once
// The one image type: bands, renders, face-on maps' pictures and masks are all an Image<T>.
//
//   galaxy::Image<float> sky(w, h);                 // one channel, zeros
//   galaxy::Image<uint8_t> mask(w, h, 1, 1);        // one channel, filled with 1
//   sky.at(x, y) = 0.5f;  mask[y * w + x] = 0;      // by pixel, or by flat index like the vector it holds
//   const float* rgb = render.pixel(x, y);          // a pixel's interleaved channels
//
// Row-major, row 0 at the top, channels interleaved: pixel (x, y) is column x, row y, and its centre has
// coordinates (x, y). A float image marks a blank pixel with NaN. `Band` (an input picture with the file it came
// from, image_input.h) and `ImageRGB` (three channels, the renderers' output, image_io.h) are Image<float>s with
// that meaning fixed, so every function that only needs pixels takes an Image<float>.
//
// Written here rather than kept as OpenImageIO's ImageBuf: OpenImageIO is a module opened on first use
// (oiio_module.h), so the library's own types must not depend on its headers; an Image's buffer is what ImageBuf
// wraps without a copy (ImageSpec(w, h, channels, FLOAT) over data()).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace galaxy {

template <class T>
struct Image {
    int width = 0, height = 0;
    int channels = 1;
    std::vector<T> data; ///< channels * width * height

    Image() = default;
    Image(int w, int h, int c = 1, T fill = T(0)) : width(w), height(h), channels(c), data(size_t(w) * h * c, fill) {}

    size_t pixelCount() const { return size_t(width) * height; }
    bool empty() const { return data.empty(); }
    /// The same width and height (channels may differ: a mask beside an RGB band).
    template <class U>
    bool sameSize(const Image<U>& o) const { return width == o.width && height == o.height; }

    T& at(int x, int y, int c = 0) { return data[(size_t(y) * width + x) * channels + c]; }
    const T& at(int x, int y, int c = 0) const { return data[(size_t(y) * width + x) * channels + c]; }
    T* pixel(int x, int y) { return &data[(size_t(y) * width + x) * channels]; }
    const T* pixel(int x, int y) const { return &data[(size_t(y) * width + x) * channels]; }

    // Flat access, so the loops over every value read as over the vector underneath.
    T& operator[](size_t i) { return data[i]; }
    const T& operator[](size_t i) const { return data[i]; }
    size_t size() const { return data.size(); }
};

using Mask = Image<uint8_t>;

} // namespace galaxy
