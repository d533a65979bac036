#include "galaxy/core/error.h"

namespace galaxy {

IoError::IoError(const std::string& path, const std::string& what)
    : Error(path + ": " + what), mPath(path) {}

} // namespace galaxy
