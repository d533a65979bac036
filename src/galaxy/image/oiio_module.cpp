// Opening the OpenImageIO module (oiio_module.h).
#include "galaxy/image/oiio_module.h"

#include "galaxy/core/data_dir.h"
#include "galaxy/core/error.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

namespace galaxy::oiio {

namespace {

constexpr const char* kModuleName = "libgalaxyvdb_oiio.so";

const Api* load(std::string& tried)
{
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("GALAXYVDB_OIIO_MODULE"); env && *env) candidates.push_back(env);
    const std::string exe = executableDir();
    if (!exe.empty()) {
        // Installed: <prefix>/bin and <prefix>/lib/galaxyvdb. Build tree: build/src/galaxyvdb, build/tests/... and
        // build/lib/galaxyvdb.
        for (const char* up : {"..", "../.."})
            candidates.push_back((std::filesystem::path(exe) / up / "lib/galaxyvdb" / kModuleName).lexically_normal().string());
    }
    for (const std::string& path : candidates) {
        tried += (tried.empty() ? "" : ", ") + path;
        if (!std::filesystem::exists(path)) continue;
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            tried += std::string(" (") + dlerror() + ")";
            continue;
        }
        using Entry = const Api* (*)();
        const auto entry = reinterpret_cast<Entry>(dlsym(handle, "galaxyvdb_oiio_api"));
        const Api* a = entry ? entry() : nullptr;
        if (a && a->abi == kAbi) return a; // kept open for the process's life
        tried += a ? " (built for another version of galaxyvdb)" : " (not the galaxyvdb OpenImageIO module)";
        dlclose(handle);
    }
    return nullptr;
}

} // namespace

const Api& api()
{
    static std::once_flag once;
    static const Api* table = nullptr;
    static std::string tried;
    std::call_once(once, [] { table = load(tried); });
    if (!table) {
        throw Error("cannot load galaxyvdb's OpenImageIO module " + std::string(kModuleName) + " (tried " +
                    (tried.empty() ? std::string("nothing: the executable's folder is unknown") : tried) +
                    "); reinstall (cmake --install) or set $GALAXYVDB_OIIO_MODULE to its path");
    }
    return *table;
}

} // namespace galaxy::oiio
