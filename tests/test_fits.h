#pragma once
// Writing small FITS files for the tests (cfitsio), with header keywords of the test's choosing.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace galaxy::test {

// Creates a FITS file with one 2D image of the given BITPIX; `keys` run before the pixels are written
// (with scaling switched off, so `raw` holds the stored values).
template <typename T>
inline void writeFits(const std::string& path, int bitpix, int datatype, int w, int h, const std::vector<T>& raw,
               const std::function<void(fitsfile*, int*)>& keys = {})
{
    fitsfile* f = nullptr;
    int status = 0;
    std::remove(path.c_str());
    ASSERT_EQ(fits_create_file(&f, path.c_str(), &status), 0);
    long naxes[2] = {w, h};
    ASSERT_EQ(fits_create_img(f, bitpix, 2, naxes, &status), 0);
    if (keys) keys(f, &status);
    ASSERT_EQ(status, 0);
    fits_set_bscale(f, 1.0, 0.0, &status); // write stored values as given
    if (bitpix != FLOAT_IMG && bitpix != DOUBLE_IMG) fits_set_imgnull(f, 0, &status);
    long first[2] = {1, 1};
    ASSERT_EQ(fits_write_pix(f, datatype, first, long(raw.size()), (void*)raw.data(), &status), 0);
    ASSERT_EQ(fits_close_file(f, &status), 0);
}

} // namespace galaxy::test
