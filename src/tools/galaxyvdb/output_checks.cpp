// Checks shared by the subcommands that write images, made before any work or output starts.
#include "commands.h"

#include "galaxy/core/error.h"
#include "galaxy/core/memory.h"

#include <cmath>

namespace galaxyvdb {

void requireImageMemory(const std::string& what, int width, int height, double bytesPerPixel)
{
    if (width < 1 || height < 1) return; // the camera's own check names a bad size
    const double bytes = std::ceil(double(width) * double(height) * bytesPerPixel);
    galaxy::requireMemory(std::uint64_t(bytes),
                          what + " of " + std::to_string(width) + "x" + std::to_string(height) + " (image buffers)",
                          "choose a smaller --width/--height");
}

} // namespace galaxyvdb
