// Galaxy volume files: OpenVDB grids plus MODEL.md §7 metadata.
//
// [SECTION] Metadata helpers   [SECTION] Validation   [SECTION] Writing   [SECTION] Reading   [SECTION] info
#include "galaxy/vdb/volume_io.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/core/memory.h"
#include "galaxy/model/extinction.h"

#include <nlohmann/json.hpp>
#include <openvdb/io/File.h>
#include <openvdb/tools/Morphology.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

namespace galaxy {

namespace fs = std::filesystem;

void initVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

namespace {
template<typename GridT>
void zeroInactive(GridT& grid)
{
    using V = typename GridT::ValueType;
    for (auto it = grid.tree().beginValueOff(); it; ++it) it.setValue(V(0));
}
} // namespace

void zeroInactiveValues(GalaxyVolume& vol)
{
    if (vol.density) zeroInactive(*vol.density);
    if (vol.illumination) zeroInactive(*vol.illumination);
    if (vol.emission) zeroInactive(*vol.emission);
    // The star-colour map is neutral (1) wherever it is not stored.
    if (vol.star_color_map)
        for (auto it = vol.star_color_map->tree().beginValueOff(); it; ++it) it.setValue(openvdb::Vec3s(1.0f));
}

GalaxyVolume volumeFromDense(DenseGrid& kappa, DenseGrid& light, double voxel_size, double active_fraction)
{
    initVdb();
    const auto sparsify = [&](DenseGrid& d) {
        float peak = 0.0f;
        for (size_t q = 0; q < d.valueCount(); ++q) peak = std::max(peak, d.data()[q]);
        const float cut = float(active_fraction) * peak;
        for (size_t q = 0; q < d.valueCount(); ++q)
            if (d.data()[q] < cut) d.data()[q] = 0.0f;
    };
    sparsify(kappa);
    sparsify(light);
    openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(voxel_size);
    xf->postTranslate(openvdb::Vec3d(0.5 * voxel_size));
    GalaxyVolume vol;
    vol.density = openvdb::FloatGrid::create(0.0f);
    vol.illumination = openvdb::FloatGrid::create(0.0f);
    for (auto [grid, dense] : {std::pair{vol.density, &kappa}, std::pair{vol.illumination, &light}}) {
        grid->setTransform(xf);
        openvdb::tools::copyFromDense(*dense, *grid, 0.0f); // values equal to the background stay inactive
        grid->tree().prune();
    }
    vol.density->setName("density");
    vol.illumination->setName("illumination");
    zeroInactiveValues(vol);
    return vol;
}

void setStarColorMap(GalaxyVolume& vol, const std::function<openvdb::Vec3s(const openvdb::Vec3d&)>& colour)
{
    initVdb();
    auto grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(1.0f));
    grid->setTransform(vol.illumination->transform().copy());
    grid->setName("star_color_map");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->tree().topologyUnion(vol.illumination->tree());
    // One voxel wider than the star light: every trilinear sample with light in it sees the map, not the background.
    openvdb::tools::dilateActiveValues(grid->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
    grid->tree().voxelizeActiveTiles();
    const openvdb::math::Transform& xf = grid->transform();
    for (auto it = grid->beginValueOn(); it; ++it) it.setValue(colour(xf.indexToWorld(it.getCoord())));
    vol.star_color_map = grid;
    vol.star_color_plane = false;
}

void setStarColorPlane(GalaxyVolume& vol, const std::function<openvdb::Vec3s(double x, double y)>& colour)
{
    initVdb();
    auto grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(1.0f));
    grid->setTransform(vol.illumination->transform().copy());
    grid->setName("star_color_plane");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    // The star light's footprint in layer 0, then one voxel wider in x and y (a 3D dilation of one layer,
    // whose layer 0 is the 2D dilation; the layers it adds at -1 and 1 are dropped below).
    openvdb::BoolGrid footprint(false);
    {
        auto acc = footprint.getAccessor();
        for (auto it = vol.illumination->cbeginValueOn(); it; ++it) {
            const openvdb::CoordBBox b = it.getBoundingBox();
            for (int x = b.min().x(); x <= b.max().x(); ++x)
                for (int y = b.min().y(); y <= b.max().y(); ++y) acc.setValueOn(openvdb::Coord(x, y, 0));
        }
    }
    openvdb::tools::dilateActiveValues(footprint.tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
    const openvdb::math::Transform& xf = grid->transform();
    auto acc = grid->getAccessor();
    for (auto it = footprint.cbeginValueOn(); it; ++it) {
        const openvdb::Coord ijk = it.getCoord();
        if (ijk.z() != 0) continue;
        const openvdb::Vec3d p = xf.indexToWorld(ijk);
        acc.setValue(ijk, colour(p.x(), p.y()));
    }
    vol.star_color_map = grid;
    vol.star_color_plane = true;
}

Bounds activeWorldBounds(const GalaxyVolume& vol)
{
    Bounds b;
    openvdb::CoordBBox ibox;
    bool any = false;
    auto add = [&](const openvdb::GridBase* g) {
        if (!g || g->activeVoxelCount() == 0) return;
        const openvdb::CoordBBox bb = g->evalActiveVoxelBoundingBox();
        if (!any) ibox = bb; else ibox.expand(bb);
        any = true;
    };
    add(vol.density.get());
    add(vol.illumination.get());
    add(vol.emission.get());
    if (!any) return b;
    // Voxel faces: centres at integer index coordinates, faces half a voxel out.
    const openvdb::Vec3d lo = ibox.min().asVec3d() - openvdb::Vec3d(0.5);
    const openvdb::Vec3d hi = ibox.max().asVec3d() + openvdb::Vec3d(0.5);
    const openvdb::BBoxd w = vol.density->transform().indexToWorld(openvdb::BBoxd(lo, hi)); // the corners' box
    b.min = glm::dvec3(w.min().x(), w.min().y(), w.min().z());
    b.max = glm::dvec3(w.max().x(), w.max().y(), w.max().z());
    b.empty = false;
    return b;
}

// [SECTION] Metadata helpers ------------------------------------------------------------------------
namespace {

const std::set<std::string> kModelKeys = {"galaxyvdb_version", "model_version", "length_unit", "albedo",
                                          "r_v", "wavelengths_um", "extinction_ratio", "star_color",
                                          "direct_emission", "p_table_tau_max", "p_table"};

std::string joinFloats(const std::vector<float>& v)
{
    std::ostringstream os;
    os.precision(9);
    for (size_t i = 0; i < v.size(); ++i) os << (i ? "," : "") << v[i];
    return os.str();
}

class MetaReader {
public:
    MetaReader(const openvdb::MetaMap& m, const std::string& path, std::vector<std::string>& warnings)
        : mMeta(m), mPath(path), mWarnings(warnings) {}

    void missing(const std::string& key, const std::string& fallback)
    {
        mWarnings.push_back("metadata '" + key + "' missing, using the default " + fallback);
    }
    [[noreturn]] void malformed(const std::string& key, const std::string& why) const
    {
        throw IoError(mPath, "metadata '" + key + "' is malformed: " + why);
    }

    bool has(const std::string& key) const { return bool(mMeta[key]); }

    double number(const std::string& key, double fallback)
    {
        openvdb::Metadata::ConstPtr m = mMeta[key];
        if (!m) {
            missing(key, std::to_string(fallback));
            return fallback;
        }
        double v = 0.0;
        if (auto f = openvdb::DynamicPtrCast<const openvdb::FloatMetadata>(m)) v = f->value();
        else if (auto d = openvdb::DynamicPtrCast<const openvdb::DoubleMetadata>(m)) v = d->value();
        else if (auto i = openvdb::DynamicPtrCast<const openvdb::Int32Metadata>(m)) v = i->value();
        else if (auto l = openvdb::DynamicPtrCast<const openvdb::Int64Metadata>(m)) v = double(l->value());
        else malformed(key, "expected a number, found type " + m->typeName());
        if (!std::isfinite(v)) malformed(key, "not a finite number");
        return v;
    }

    glm::vec3 vec3(const std::string& key, const glm::vec3& fallback)
    {
        openvdb::Metadata::ConstPtr m = mMeta[key];
        if (!m) {
            std::ostringstream os;
            os << "(" << fallback.x << ", " << fallback.y << ", " << fallback.z << ")";
            missing(key, os.str());
            return fallback;
        }
        openvdb::Vec3d v;
        if (auto f = openvdb::DynamicPtrCast<const openvdb::Vec3SMetadata>(m)) v = f->value();
        else if (auto d = openvdb::DynamicPtrCast<const openvdb::Vec3DMetadata>(m)) v = d->value();
        else malformed(key, "expected a vec3 of float or double, found type " + m->typeName());
        if (!std::isfinite(v.x()) || !std::isfinite(v.y()) || !std::isfinite(v.z())) malformed(key, "not finite");
        return glm::vec3(float(v.x()), float(v.y()), float(v.z()));
    }

    std::string string(const std::string& key, const std::string& fallback, bool warn = true)
    {
        openvdb::Metadata::ConstPtr m = mMeta[key];
        if (!m) {
            if (warn) missing(key, "'" + fallback + "'");
            return fallback;
        }
        auto s = openvdb::DynamicPtrCast<const openvdb::StringMetadata>(m);
        if (!s) malformed(key, "expected a string, found type " + m->typeName());
        return s->value();
    }

    std::vector<float> floatList(const std::string& key)
    {
        const std::string s = string(key, "", false);
        std::vector<float> out;
        const char* p = s.data();
        const char* end = s.data() + s.size();
        while (p < end) {
            while (p < end && (*p == ' ' || *p == '\n')) ++p;
            float v = 0.0f;
            auto [q, ec] = std::from_chars(p, end, v);
            if (ec != std::errc() || !std::isfinite(v)) {
                malformed(key, "entry " + std::to_string(out.size()) + " is not a number");
            }
            out.push_back(v);
            p = q;
            while (p < end && *p == ' ') ++p;
            if (p < end) {
                if (*p != ',') malformed(key, "expected ',' after entry " + std::to_string(out.size() - 1));
                ++p;
            }
        }
        return out;
    }

private:
    const openvdb::MetaMap& mMeta;
    const std::string& mPath;
    std::vector<std::string>& mWarnings;
};

} // namespace

// [SECTION] Validation ------------------------------------------------------------------------------
namespace {

void checkTransform(const std::string& path, const openvdb::GridBase& g)
{
    const openvdb::math::Transform& xf = g.transform();
    const double det = xf.baseMap()->determinant();
    const openvdb::Vec3d vs = xf.voxelSize();
    if (!std::isfinite(det) || std::abs(det) < 1e-300 || !(vs[0] > 0.0) || !std::isfinite(vs[0])) {
        throw IoError(path, "grid '" + g.getName() + "' has a non-invertible transform");
    }
    if (!xf.isLinear() || !xf.hasUniformScale()) {
        std::ostringstream os;
        os << "grid '" << g.getName() << "' has a non-uniform transform (voxel size " << vs
           << "); galaxyvdb needs cubic voxels";
        throw IoError(path, os.str());
    }
    if (!voxelSizeInRange(vs[0])) {
        std::ostringstream os;
        os << "grid '" << g.getName() << "' has a voxel size of " << formatNumber(vs[0]) << " kpc, outside the "
           << formatNumber(kMinVoxelKpc) << " to " << formatNumber(kMaxVoxelKpc) << " kpc galaxyvdb renders (a galaxy's voxels are about 0.01 to 1 kpc)";
        throw IoError(path, os.str());
    }
}

// Our own loop rather than tools::Diagnose with CheckFinite and CheckMin: those count the bad values, and a user
// needs the first one's voxel and value to find what wrote it.
template<typename GridT>
void checkValues(const std::string& path, const GridT& g, bool unitBackground = false)
{
    const auto bg = g.background();
    if (unitBackground) {
        if (!openvdb::math::isExactlyEqual(bg, typename GridT::ValueType(1)))
            throw IoError(path, "grid '" + g.getName() + "' must have the background (1, 1, 1) (a neutral star colour)");
    } else if (!openvdb::math::isZero(bg)) {
        throw IoError(path, "grid '" + g.getName() + "' has a non-zero background");
    }
    for (auto it = g.cbeginValueOn(); it; ++it) {
        const auto v = *it;
        bool bad = false;
        if constexpr (std::is_same_v<std::decay_t<decltype(v)>, float>) {
            bad = !std::isfinite(v) || v < 0.0f;
        } else {
            for (int c = 0; c < 3; ++c) bad = bad || !std::isfinite(v[c]) || v[c] < 0.0f;
        }
        if (bad) {
            std::ostringstream os;
            os << "grid '" << g.getName() << "' has an invalid value " << v << " at " << it.getCoord()
               << " (values must be finite and >= 0)";
            throw IoError(path, os.str());
        }
    }
}

/// A star-colour plane holds one voxel layer, at index z = 0 (MODEL.md §2).
void checkPlane(const std::string& path, const openvdb::Vec3SGrid& g)
{
    const openvdb::CoordBBox b = g.evalActiveVoxelBoundingBox();
    if (!g.empty() && (b.min().z() != 0 || b.max().z() != 0)) {
        std::ostringstream os;
        os << "grid 'star_color_plane' must be one voxel layer at index z = 0; its active voxels span z " << b.min().z()
           << " to " << b.max().z();
        throw IoError(path, os.str());
    }
}

} // namespace

// [SECTION] Writing ---------------------------------------------------------------------------------
void writeVolume(const std::string& path, const GalaxyVolume& vol, const WriteOptions& opt)
{
    initVdb();
    if (!vol.density || !vol.illumination) throw IoError(path, "a galaxy volume needs density and illumination grids");
    vol.model.validate();
    // Never write what readVolume would refuse.
    checkTransform(path, *vol.density);
    checkValues(path, *vol.density);
    checkTransform(path, *vol.illumination);
    checkValues(path, *vol.illumination);
    if (vol.emission) {
        checkTransform(path, *vol.emission);
        checkValues(path, *vol.emission);
    }
    if (vol.star_color_map) {
        checkTransform(path, *vol.star_color_map);
        checkValues(path, *vol.star_color_map, true);
        if (vol.star_color_plane) checkPlane(path, *vol.star_color_map);
    }

    openvdb::GridPtrVec grids;
    auto prepare = [&](openvdb::GridBase::Ptr g, const char* name) {
        g->setName(name);
        g->setGridClass(openvdb::GRID_FOG_VOLUME);
        g->setSaveFloatAsHalf(opt.half);
        grids.push_back(g);
    };
    // Shallow copies: naming and flags must not change the caller's grids.
    prepare(vol.density->copyGrid(), "density");
    prepare(vol.illumination->copyGrid(), "illumination");
    if (vol.emission) prepare(vol.emission->copyGrid(), "emission");
    if (vol.star_color_map) prepare(vol.star_color_map->copyGrid(), vol.starColorGridName());

    openvdb::MetaMap meta;
    const ModelParams& m = vol.model;
    meta.insertMeta("galaxyvdb_version", openvdb::StringMetadata(GALAXYVDB_VERSION));
    meta.insertMeta("model_version", openvdb::Int32Metadata(kModelVersion));
    meta.insertMeta("length_unit", openvdb::StringMetadata(vol.length_unit));
    meta.insertMeta("albedo", openvdb::DoubleMetadata(m.albedo));
    meta.insertMeta("r_v", openvdb::DoubleMetadata(m.r_v));
    auto v3 = [](const glm::vec3& v) { return openvdb::Vec3SMetadata(openvdb::Vec3s(v.x, v.y, v.z)); };
    meta.insertMeta("wavelengths_um", v3(m.wavelengths_um));
    meta.insertMeta("extinction_ratio", v3(m.extinction_ratio));
    meta.insertMeta("star_color", v3(m.star_color));
    meta.insertMeta("direct_emission", openvdb::DoubleMetadata(m.direct_emission));
    meta.insertMeta("p_table_tau_max", openvdb::DoubleMetadata(m.p_table.tau_max));
    meta.insertMeta("p_table", openvdb::StringMetadata(joinFloats(m.p_table.P)));
    for (const auto& [k, v] : vol.provenance) {
        if (kModelKeys.count(k)) throw IoError(path, "provenance key '" + k + "' clashes with a model key");
        meta.insertMeta(k, openvdb::StringMetadata(v));
    }

    AtomicFile out(path);
    try {
        openvdb::io::File file(out.tempPath());
        file.setCompression(openvdb::io::COMPRESS_ACTIVE_MASK |
                            (openvdb::io::Archive::hasBloscCompression() ? openvdb::io::COMPRESS_BLOSC
                                                                         : openvdb::io::COMPRESS_ZIP));
        file.write(grids, meta);
        file.close();
    } catch (const openvdb::Exception& e) {
        throw IoError(path, std::string("cannot write: ") + e.what());
    }
    out.commit();
}

// [SECTION] Reading ---------------------------------------------------------------------------------
namespace {

template<typename GridT>
typename GridT::Ptr requireGrid(const std::string& path, const openvdb::GridPtrVec& grids,
                                 const std::string& name, bool optional, bool unitBackground = false)
{
    for (const auto& g : grids) {
        if (g->getName() != name) continue;
        auto typed = openvdb::gridPtrCast<GridT>(g);
        if (!typed) {
            throw IoError(path, "grid '" + name + "' has type " + g->valueType() + ", expected " +
                                    openvdb::typeNameAsString<typename GridT::ValueType>());
        }
        checkTransform(path, *typed);
        checkValues(path, *typed, unitBackground);
        return typed;
    }
    if (optional) return nullptr;
    std::string present;
    for (const auto& g : grids) present += (present.empty() ? "" : ", ") + ("'" + g->getName() + "'");
    throw IoError(path, "no '" + name + "' grid (grids present: " + (present.empty() ? "none" : present) + ")");
}

struct OpenedFile {
    openvdb::GridPtrVec grids;
    openvdb::MetaMap::Ptr meta;
};

/// OpenVDB's message, whitespace runs collapsed and cut to a readable length (a corrupt file can make
/// it quote a "grid type" of gigabytes of garbage).
std::string brief(const char* what)
{
    std::string out;
    for (const char* c = what; *c && out.size() < 240; ++c) {
        const bool space = std::isspace(static_cast<unsigned char>(*c)) || !std::isprint(static_cast<unsigned char>(*c));
        if (space && (out.empty() || out.back() == ' ')) continue;
        out += space ? ' ' : *c;
    }
    if (out.size() >= 240) out += "...";
    return out;
}

// Walks the container structure of a VDB file (OpenVDB's io::Archive/File layout: header, file-level
// metadata, grid descriptors with their end offsets) checking every length and offset against the file
// size, before OpenVDB reads it. OpenVDB trusts the lengths it reads, so a truncated or corrupt file can
// make it allocate gigabytes for a "string"; this turns such a file into a clear error instead. Only
// files of format version >= 222 (OpenVDB 3+) are walked; older ones go to OpenVDB as they are.
void checkContainer(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path, "cannot open for reading");
    in.seekg(0, std::ios::end);
    const std::uint64_t size = std::uint64_t(in.tellg());
    in.seekg(0);
    const auto corrupt = [&](const std::string& what) {
        throw IoError(path, "truncated or corrupt VDB file (" + what + ", file of " + std::to_string(size) + " bytes)");
    };
    const auto pos = [&] { return std::uint64_t(in.tellg()); };
    const auto need = [&](std::uint64_t n, const char* what) {
        if (!in || pos() + n > size) corrupt(std::string(what) + " runs past the end");
    };
    const auto u32 = [&](const char* what) {
        need(4, what);
        std::uint32_t v = 0;
        in.read(reinterpret_cast<char*>(&v), 4);
        return v;
    };
    const auto i64 = [&](const char* what) {
        need(8, what);
        std::int64_t v = 0;
        in.read(reinterpret_cast<char*>(&v), 8);
        return v;
    };
    const auto skip = [&](std::uint64_t n, const char* what) {
        need(n, what);
        in.seekg(std::streamoff(n), std::ios::cur);
    };
    if (size < 8) throw IoError(path, "not a VDB file");
    if (i64("magic number") != std::int64_t(openvdb::OPENVDB_MAGIC)) throw IoError(path, "not a VDB file");
    const std::uint32_t version = u32("file version");
    if (version < 222) return;
    u32("library major version");
    u32("library minor version");
    need(1, "grid offsets flag");
    char hasOffsets = 0;
    in.read(&hasOffsets, 1);
    skip(36, "file UUID");
    const std::uint32_t nMeta = u32("metadata count");
    for (std::uint32_t i = 0; i < nMeta; ++i) {
        skip(u32("metadata name length"), "metadata name");
        skip(u32("metadata type length"), "metadata type");
        skip(u32("metadata value length"), "metadata value");
    }
    if (!hasOffsets) return;
    const std::uint32_t nGrids = u32("grid count");
    for (std::uint32_t g = 0; g < nGrids; ++g) {
        skip(u32("grid name length"), "grid name");
        skip(u32("grid type length"), "grid type");
        skip(u32("instance parent length"), "instance parent name");
        const std::int64_t gridPos = i64("grid offset"), blockPos = i64("block offset"), endPos = i64("end offset");
        if (gridPos < std::int64_t(pos()) || blockPos < gridPos || endPos < blockPos || std::uint64_t(endPos) > size)
            corrupt("grid " + std::to_string(g + 1) + " of " + std::to_string(nGrids) + " ends at byte " + std::to_string(endPos));
        in.seekg(endPos);
    }
}

OpenedFile openAll(const std::string& path)
{
    initVdb();
    std::error_code ec;
    if (!fs::exists(path, ec)) throw IoError(path, "no such file");
    if (!fs::is_regular_file(path, ec)) throw IoError(path, "not a regular file");
    checkContainer(path);
    OpenedFile r;
    try {
        openvdb::io::File file(path);
        file.open(/*delayLoad=*/false);
        r.meta = file.getMetadata();
        r.grids = *file.getGrids();
        file.close();
    } catch (const openvdb::ArithmeticError& e) {
        throw IoError(path, std::string("a grid has a non-invertible transform (") + e.what() + ")");
    } catch (const openvdb::IoError& e) {
        const std::string what = brief(e.what());
        if (what.find("not a VDB") != std::string::npos || what.find("magic") != std::string::npos)
            throw IoError(path, "not a VDB file");
        throw IoError(path, "cannot read as VDB (" + what + "); the file may be truncated or corrupt");
    } catch (const openvdb::Exception& e) {
        throw IoError(path, "cannot read as VDB (" + brief(e.what()) + "); the file may be truncated or corrupt");
    } catch (const std::exception& e) {
        throw IoError(path, "cannot read as VDB (" + brief(e.what()) + "); the file may be truncated or corrupt");
    }
    return r;
}

// The index box's extent along each axis, in 64 bits: a box from -2e9 to 2e9 overflows openvdb's int32 dim().
openvdb::Vec3d boxExtent(const openvdb::CoordBBox& bb)
{
    return {double(std::int64_t(bb.max().x()) - bb.min().x() + 1), double(std::int64_t(bb.max().y()) - bb.min().y() + 1),
            double(std::int64_t(bb.max().z()) - bb.min().z() + 1)};
}

// The march's cost grows with the index extent (its HDDA steps through every node of the box), and rendering makes
// every active tile voxels (the march mask, the baked emission): a small file of tiles or of two far voxels can
// declare more than the machine holds or a march of minutes. Both are counted without densifying (tiles count their
// voxels) and refused, naming the file, before anything is allocated for them.
void checkVolumeBudget(const std::string& path, const GalaxyVolume& vol)
{
    constexpr double kMaxExtent = double(1 << 20);
    std::uint64_t voxels = 0, tiles = 0, bytes = 0;
    // What is in memory already (the leaves) is not counted again: a tile's voxels, made voxels, are.
    const auto count = [&](const openvdb::GridBase::ConstPtr& g, std::uint64_t valueBytes) {
        if (!g) return;
        const std::uint64_t n = g->activeVoxelCount();
        std::uint64_t inLeaves = n;
        if (auto f = openvdb::gridConstPtrCast<openvdb::FloatGrid>(g)) {
            tiles += f->tree().activeTileCount();
            inLeaves = f->tree().activeLeafVoxelCount();
        } else if (auto v = openvdb::gridConstPtrCast<openvdb::Vec3SGrid>(g)) {
            tiles += v->tree().activeTileCount();
            inLeaves = v->tree().activeLeafVoxelCount();
        }
        voxels += n;
        bytes += (n - std::min(n, inLeaves)) * valueBytes;
        if (n == 0) return;
        const openvdb::Vec3d e = boxExtent(g->evalActiveVoxelBoundingBox());
        if (std::max({e.x(), e.y(), e.z()}) > kMaxExtent) {
            std::ostringstream os;
            os << "grid '" << g->getName() << "' spans " << std::int64_t(e.x()) << " x " << std::int64_t(e.y()) << " x "
               << std::int64_t(e.z()) << " voxels; more than " << std::int64_t(kMaxExtent)
               << " along an axis is not a volume galaxyvdb renders (its march would take minutes)";
            throw IoError(path, os.str());
        }
    };
    count(vol.density, 4);
    count(vol.illumination, 4);
    count(vol.emission, 12);
    count(vol.star_color_map, 12);
    // The march mask and a baked emission over the grids' union (at least the larger of the two; mostly just that).
    bytes += std::max(vol.density->activeVoxelCount(), vol.illumination->activeVoxelCount()) * 13;
    const AvailableMemory avail = availableMemory();
    if (avail.bytes == 0 || bytes <= avail.bytes) return;
    std::ostringstream os;
    os << "its grids declare " << double(voxels) << " active voxels (" << tiles << " active tiles among them), which need about "
       << formatBytes(bytes) << " of memory once rendering makes them voxels, but only " << formatBytes(avail.bytes)
       << " is available (" << avail.source << ")";
    throw IoError(path, os.str());
}

} // namespace

GalaxyVolume readVolume(const std::string& path)
{
    OpenedFile f = openAll(path);
    GalaxyVolume vol;
    vol.density = requireGrid<openvdb::FloatGrid>(path, f.grids, "density", false);
    vol.illumination = requireGrid<openvdb::FloatGrid>(path, f.grids, "illumination", false);
    vol.emission = requireGrid<openvdb::Vec3SGrid>(path, f.grids, "emission", true);
    vol.star_color_map = requireGrid<openvdb::Vec3SGrid>(path, f.grids, "star_color_plane", true, true);
    vol.star_color_plane = bool(vol.star_color_map);
    if (vol.star_color_plane) checkPlane(path, *vol.star_color_map);
    else vol.star_color_map = requireGrid<openvdb::Vec3SGrid>(path, f.grids, "star_color_map", true, true);
    checkVolumeBudget(path, vol);
    zeroInactiveValues(vol);
    const openvdb::math::Transform& xf = vol.density->transform();
    if (vol.illumination->transform() != xf || (vol.emission && vol.emission->transform() != xf) ||
        (vol.star_color_map && vol.star_color_map->transform() != xf)) {
        throw IoError(path, "grids 'density' and 'illumination' (and 'emission', '" + std::string(vol.starColorGridName()) +
                                "') must share one transform");
    }

    // Model parameters (MODEL.md §7): missing keys fall back to the defaults and are reported.
    MetaReader meta(*f.meta, path, vol.warnings);
    const int version = int(meta.number("model_version", kModelVersion));
    if (version != kModelVersion) {
        throw IoError(path, "model_version " + std::to_string(version) + " is not supported (this build reads " +
                                std::to_string(kModelVersion) + ")");
    }
    ModelParams& m = vol.model;
    vol.length_unit = meta.string("length_unit", "kpc");
    m.albedo = meta.number("albedo", 0.6);
    m.r_v = meta.number("r_v", 3.1);
    m.wavelengths_um = meta.vec3("wavelengths_um", m.wavelengths_um);
    try {
        m.extinction_ratio = meta.vec3("extinction_ratio", extinctionRatios(m.wavelengths_um, m.r_v));
        m.star_color = meta.vec3("star_color", m.star_color);
        m.direct_emission = meta.number("direct_emission", 0.0);
        m.p_table.tau_max = meta.number("p_table_tau_max", 10.0);
        m.p_table.albedo = m.albedo;
        if (meta.has("p_table")) {
            m.p_table.P = meta.floatList("p_table");
        } else {
            PTableOptions opt;
            opt.albedo = m.albedo;
            opt.tau_max = m.p_table.tau_max;
            meta.missing("p_table", "(recomputed: " + std::to_string(opt.entries) + " entries, " +
                                        std::to_string(opt.photons) + " photons, seed " + std::to_string(opt.seed) + ")");
            m.p_table = computePTable(opt).table;
        }
        m.validate();
    } catch (const InputError& e) {
        throw IoError(path, std::string("invalid model metadata: ") + e.what());
    }
    for (auto it = f.meta->beginMeta(); it != f.meta->endMeta(); ++it) {
        if (!kModelKeys.count(it->first)) vol.provenance[it->first] = it->second->str();
    }
    return vol;
}

// [SECTION] info ------------------------------------------------------------------------------------
nlohmann::json describeVolumeFile(const std::string& path)
{
    OpenedFile f = openAll(path);
    nlohmann::json j;
    j["file"] = path;
    j["file_size_bytes"] = fs::file_size(path);
    j["grids"] = nlohmann::json::array();
    for (const auto& g : f.grids) {
        nlohmann::json gj;
        gj["name"] = g->getName();
        gj["type"] = g->valueType();
        gj["class"] = openvdb::GridBase::gridClassToString(g->getGridClass());
        gj["active_voxels"] = g->activeVoxelCount();
        gj["memory_bytes"] = g->memUsage();
        gj["saved_as_half"] = g->saveFloatAsHalf();
        const openvdb::Vec3d vs = g->transform().voxelSize();
        gj["voxel_size"] = {vs.x(), vs.y(), vs.z()};
        if (g->activeVoxelCount() > 0) {
            const openvdb::CoordBBox bb = g->evalActiveVoxelBoundingBox();
            gj["index_bounds"] = {{bb.min().x(), bb.min().y(), bb.min().z()}, {bb.max().x(), bb.max().y(), bb.max().z()}};
            const openvdb::Vec3d lo = g->indexToWorld(bb.min().asVec3d() - openvdb::Vec3d(0.5));
            const openvdb::Vec3d hi = g->indexToWorld(bb.max().asVec3d() + openvdb::Vec3d(0.5));
            gj["world_bounds"] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), hi.z()}};
            const openvdb::Vec3d d = boxExtent(bb);
            gj["active_fraction_of_bounds"] = double(g->activeVoxelCount()) / (d.x() * d.y() * d.z());
        }
        j["grids"].push_back(gj);
    }
    // Metadata as JSON values: numbers as numbers (full precision), vec3 as arrays, the P table as an array of
    // numbers, strings that hold JSON (provenance such as the de-projection) as that JSON, other strings as strings.
    nlohmann::json mj = nlohmann::json::object();
    for (auto it = f.meta->beginMeta(); it != f.meta->endMeta(); ++it) {
        const openvdb::Metadata& m = *it->second;
        const std::string type = m.typeName();
        nlohmann::json v;
        if (type == "float") v = static_cast<const openvdb::FloatMetadata&>(m).value();
        else if (type == "double") v = static_cast<const openvdb::DoubleMetadata&>(m).value();
        else if (type == "int32") v = static_cast<const openvdb::Int32Metadata&>(m).value();
        else if (type == "int64") v = static_cast<const openvdb::Int64Metadata&>(m).value();
        else if (type == "bool") v = static_cast<const openvdb::BoolMetadata&>(m).value();
        else if (type == "vec3s") { const auto& x = static_cast<const openvdb::Vec3SMetadata&>(m).value(); v = {x.x(), x.y(), x.z()}; }
        else if (type == "vec3d") { const auto& x = static_cast<const openvdb::Vec3DMetadata&>(m).value(); v = {x.x(), x.y(), x.z()}; }
        else if (type == "string") {
            const std::string s = static_cast<const openvdb::StringMetadata&>(m).value();
            if (it->first == "p_table") {
                v = nlohmann::json::array();
                std::istringstream in(s);
                for (std::string tok; std::getline(in, tok, ',');) {
                    char* end = nullptr;
                    const double d = std::strtod(tok.c_str(), &end);
                    v.push_back(end && *end == '\0' && !tok.empty() ? nlohmann::json(d) : nlohmann::json(tok));
                }
            } else if (!s.empty() && (s.front() == '{' || s.front() == '[')) {
                v = nlohmann::json::parse(s, nullptr, false);
                if (v.is_discarded()) v = s;
            } else {
                v = s;
            }
        } else {
            v = m.str();
        }
        mj[it->first] = v;
    }
    j["metadata"] = mj;
    try {
        GalaxyVolume v = readVolume(path);
        j["galaxy_volume"] = {{"valid", true}, {"warnings", v.warnings}};
    } catch (const IoError& e) {
        j["galaxy_volume"] = {{"valid", false}, {"problem", e.what()}};
    }
    return j;
}

} // namespace galaxy
