#pragma once
// The comparison of a reconstruction's view with the truth's through the same camera, shared by the recon tests.
#include "galaxy/image/metrics.h"

namespace galaxy::test {

/// PSNR (G) of `a` against `ref` after the least-squares gain that best matches their brightness (the
/// reconstruction's units are the input's normalised ones, the truth's its own).
inline double gainPsnrG(const ImageRGB& a, const ImageRGB& ref)
{
    double num = 0, den = 0;
    for (size_t q = 0; q < a.data.size(); ++q) num += double(a.data[q]) * ref.data[q], den += double(a.data[q]) * a.data[q];
    ImageRGB s = a;
    for (float& v : s.data) v = float(v * (den > 0 ? num / den : 1.0));
    return psnr(s, ref).y;
}

} // namespace galaxy::test
