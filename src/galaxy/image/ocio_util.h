#pragma once
// OpenColorIO behind one door: the display processor every renderer's final pixels go through
// (CPU in image_io.cpp, GPU in gpu/display_pass.cpp). Includes OCIO: keep it out of public headers.
#include "galaxy/image/image_io.h"

#include <OpenColorIO/OpenColorIO.h>

namespace galaxy {

/// scene_linear -> [look ->] display/view for `opt` (exposure not included). Throws InputError for an
/// unknown display, view or look (listing the available ones) and IoError for an unreadable config.
OCIO_NAMESPACE::ConstProcessorRcPtr displayProcessor(const DisplayOptions& opt);

} // namespace galaxy
