#pragma once
// Where the binary finds its data (the OpenColorIO config, the Blender add-on, the GLSL sources):
// <folder of the executable>/../share/galaxyvdb. `cmake --install` puts the binary in <prefix>/bin and
// the data in <prefix>/share/galaxyvdb; the build tree has the same layout (build/src/galaxyvdb,
// build/share/galaxyvdb, copied at configure time), so a moved install or build still finds it and
// no source-tree path is compiled in.
//
//   const std::string cfg = galaxy::dataPath("ocio/config.ocio"); // IoError if it is not there
#include <string>

namespace galaxy {

/// The folder holding the running executable (/proc/self/exe, symbolic links resolved); empty if unknown.
std::string executableDir();

/// <executableDir()>/../share/galaxyvdb, normalised; empty if the executable's folder is unknown.
std::string dataDir();

/// dataDir()/relative if it exists; else throws IoError naming where it looked.
std::string dataPath(const std::string& relative);

} // namespace galaxy
