// Reference CPU ray-marcher (MODEL.md §5). The per-sample maths lives in shaders/model.glsl.h.
#include "galaxy/render/raymarch.h"

#include "galaxy/core/error.h"
#include "galaxy/render/leaf_sampler.h"
#include "shaders/camera.glsl.h"
#include "shaders/model.glsl.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/RayIntersector.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <mutex>

namespace galaxy {

namespace {
using IndexRay = openvdb::math::Ray<double>;
using MaskIntersector = openvdb::tools::VolumeRayIntersector<openvdb::BoolGrid, /*NodeLevel=*/0, IndexRay>;
} // namespace

struct RayMarcher::Impl {
    openvdb::FloatGrid::ConstPtr density, illumination;
    openvdb::Vec3SGrid::ConstPtr tint; // the star-colour map, or null
    std::unique_ptr<PlaneBilinear> plane; // tint as a dense copy when it is a plane (GalaxyVolume::star_color_plane)
    openvdb::math::Transform::ConstPtr xform;
    double l = 1.0; // voxel size, world units
    MarchSettings settings;
    gx::GxModel model;
    std::vector<float> table;
    openvdb::BoolGrid::Ptr mask;
    std::unique_ptr<MaskIntersector> master; // null when nothing is active
    openvdb::CoordBBox box;                  // marchBounds(*mask)
    glm::dvec3 boxMin{0.0}, boxMax{0.0};     // the same, as gx_clip's box
    mutable std::atomic<std::uint64_t> rays{0}, samples{0}, early{0};

    gx::GxPTable ptable() const { return {table.data(), int(table.size())}; }

    // Per-thread state: accessors and a shallow copy of the intersector.
    struct Tracer {
        const Impl& im;
        LeafTrilinear<openvdb::FloatGrid> density, light;
        std::unique_ptr<LeafTrilinear<openvdb::Vec3SGrid>> tint; // a 3D star-colour map (a plane: Impl::plane)
        std::unique_ptr<MaskIntersector> inter;
        std::uint64_t rays = 0, samples = 0, early = 0;

        explicit Tracer(const Impl& impl)
            : im(impl), density(*impl.density), light(*impl.illumination),
              tint(impl.tint && !impl.plane ? std::make_unique<LeafTrilinear<openvdb::Vec3SGrid>>(*impl.tint) : nullptr),
              inter(impl.master ? std::make_unique<MaskIntersector>(*impl.master) : nullptr) {}
        ~Tracer()
        {
            im.rays += rays;
            im.samples += samples;
            im.early += early;
        }

        // One step of index length h centred at index-ray time tm: sample and integrate exactly.
        bool sampleStep(const IndexRay& ray, double tm, double h, gx::vec3& T, gx::vec3& L)
        {
            const openvdb::Vec3d p = ray(tm);
            const openvdb::Vec3i cell = openvdb::tools::local_util::floorVec3(p);
            const openvdb::Vec3d uvw = p - cell;
            const float kappa = density(cell, uvw);
            const float Lill = light(cell, uvw);
            ++samples;
            // No star light here: the source term is 0 whatever the colour and the scattering, so only the
            // transmittance changes (by exactly what gx_integrate_segment multiplies it by); with no dust either,
            // nothing does. Between the disk's layers and at its rim most samples are such (M81 dome frame inside
            // the galaxy: README, "Speed").
            if (Lill == 0.0f) {
                if (kappa == 0.0f) return true;
                T *= gx::exp(-(gx::gx_kappa(kappa, im.model) * float(h * im.l)));
                return gx::gx_max_transmittance(T) >= float(im.settings.t_min);
            }
            if (im.plane || tint) {
                const openvdb::Vec3s c = im.plane ? (*im.plane)(cell, uvw) : (*tint)(cell, uvw);
                gx::gx_march_sample_tinted(im.ptable(), kappa, Lill, gx::vec3(c.x(), c.y(), c.z()), float(h * im.l), im.model, T, L);
            } else {
                gx::gx_march_sample(im.ptable(), kappa, Lill, float(h * im.l), im.model, T, L);
            }
            return gx::gx_max_transmittance(T) >= float(im.settings.t_min);
        }

        IndexRay indexRay(const glm::dvec3& o, const glm::dvec3& d) const
        {
            const openvdb::Vec3d oi = im.xform->worldToIndex(openvdb::Vec3d(o.x, o.y, o.z));
            openvdb::Vec3d di = im.xform->worldToIndex(openvdb::Vec3d(o.x + d.x, o.y + d.y, o.z + d.z)) - oi;
            di.normalize();
            return IndexRay(oi, di, 0.0, std::numeric_limits<double>::max());
        }

        glm::vec3 trace(const glm::dvec3& o, const glm::dvec3& d)
        {
            ++rays;
            gx::vec3 T(1.0f), L(0.0f);
            if (!inter) return L;
            IndexRay ray = indexRay(o, d);
            const openvdb::Vec3d e = ray.eye(), v = ray.dir();
            double ts = 0.0, te = 0.0;
            if (!gxc::gx_clip(glm::dvec3(e.x(), e.y(), e.z()), glm::dvec3(v.x(), v.y(), v.z()), im.boxMin, im.boxMax, ts, te)) return L;
            const double h = im.settings.step;
            const auto midpoint = [&](std::int64_t k) { return gxc::gx_step_midpoint(ts, double(k), h); };
            if (!im.settings.skip_empty) {
                for (std::int64_t k = 0; midpoint(k) <= te; ++k) {
                    if (!sampleStep(ray, midpoint(k), h, T, L)) { ++early; break; }
                }
                return L;
            }
            if (!inter->setIndexRay(ray)) return L;
            // March the hit leaves. Intervals are widened a little so no midpoint falls through the
            // tiny gaps between adjacent leaves; kNext keeps any step from being taken twice. Samples
            // outside the hits are exactly 0 (the mask is dilated by the trilinear support).
            std::int64_t kNext = 0;
            double t0 = 0.0, t1 = 0.0;
            while (inter->march(t0, t1)) {
                const double eps = 1e-3;
                std::int64_t k = std::max<std::int64_t>(kNext, std::int64_t(std::ceil((t0 - eps - ts) / h - 0.5)));
                for (; midpoint(k) <= std::min(t1 + eps, te); ++k) {
                    if (!sampleStep(ray, midpoint(k), h, T, L)) { ++early; return L; }
                }
                kNext = k;
            }
            return L;
        }
    };
};

openvdb::BoolGrid::Ptr buildMarchMask(const GalaxyVolume& vol)
{
    auto mask = openvdb::BoolGrid::create(false);
    mask->setTransform(vol.density->transform().copy());
    mask->tree().topologyUnion(vol.density->tree());
    mask->tree().topologyUnion(vol.illumination->tree());
    mask->tree().voxelizeActiveTiles();
    openvdb::tools::dilateActiveValues(mask->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
    return mask;
}

openvdb::CoordBBox marchBounds(const openvdb::BoolGrid& mask)
{
    // Exactly what VolumeRayIntersector computes for its clip box.
    openvdb::CoordBBox box;
    mask.tree().root().evalActiveBoundingBox(box, /*visitVoxels=*/false);
    box.max().offset(1);
    return box;
}

RayMarcher::RayMarcher(const GalaxyVolume& vol, const MarchSettings& settings) : mImpl(std::make_unique<Impl>())
{
    if (!vol.density || !vol.illumination) throw InputError("the volume needs density and illumination grids");
    settings.validate();
    if (settings.tile < 1) throw InputError("tile must be >= 1 pixel");
    vol.model.validate();
    Impl& im = *mImpl;
    im.density = vol.density;
    im.illumination = vol.illumination;
    im.tint = vol.star_color_map;
    if (im.tint && vol.star_color_plane) im.plane = std::make_unique<PlaneBilinear>(*im.tint);
    im.xform = vol.density->transformPtr();
    if (!im.xform->hasUniformScale()) throw InputError("the grids need cubic voxels");
    im.l = vol.voxelSize();
    im.settings = settings;
    im.model = vol.model.gxModel(im.l);
    im.table = vol.model.p_table.P;

    im.mask = buildMarchMask(vol);
    if (im.mask->activeVoxelCount() > 0) {
        im.master = std::make_unique<MaskIntersector>(*im.mask);
        im.box = marchBounds(*im.mask);
        im.boxMin = glm::dvec3(im.box.min().x(), im.box.min().y(), im.box.min().z());
        im.boxMax = glm::dvec3(im.box.max().x(), im.box.max().y(), im.box.max().z());
        if (im.box != im.master->bbox()) throw Error("internal: march bounds differ from the intersector's");
    }
}

RayMarcher::~RayMarcher() = default;

glm::vec3 RayMarcher::trace(const glm::dvec3& origin, const glm::dvec3& dir) const
{
    Impl::Tracer tr(*mImpl);
    return tr.trace(origin, dir);
}

glm::vec3 RayMarcher::integrateSegment(const glm::dvec3& origin, const glm::dvec3& dir, double t0, double t1) const
{
    Impl::Tracer tr(*mImpl);
    const glm::dvec3 u = glm::normalize(dir);
    const IndexRay ray = tr.indexRay(origin, u);
    const double l = mImpl->l, h = mImpl->settings.step;
    gx::vec3 T(1.0f), L(0.0f);
    // World time t is index time t / l (uniform scale, unit direction in both spaces).
    for (double a = t0 / l, b = t1 / l; a < b;) {
        const double step = std::min(h, b - a);
        const openvdb::Vec3d p = ray(a + 0.5 * step);
        gx::gx_march_sample(mImpl->ptable(), tr.density(p), tr.light(p), float(step * l), mImpl->model, T, L);
        ++tr.samples;
        a += step;
    }
    return L;
}

ImageRGB RayMarcher::render(const Camera& cam, const std::function<void(double)>& progress) const
{
    const int W = cam.spec().width, H = cam.spec().height, ts = mImpl->settings.tile;
    ImageRGB img(W, H);
    const int tx = (W + ts - 1) / ts, ty = (H + ts - 1) / ts, tiles = tx * ty;
    std::atomic<int> done{0};
    std::mutex progressMutex;
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& range) {
        Impl::Tracer tr(*mImpl);
        for (int t = range.begin(); t != range.end(); ++t) {
            const int x0 = (t % tx) * ts, y0 = (t / tx) * ts;
            for (int y = y0; y < std::min(H, y0 + ts); ++y) {
                for (int x = x0; x < std::min(W, x0 + ts); ++x) {
                    const CameraRay r = cam.ray(x + 0.5, y + 0.5);
                    if (!r.valid) continue;
                    const glm::vec3 c = tr.trace(r.origin, r.dir);
                    float* px = img.pixel(x, y);
                    px[0] = c.x;
                    px[1] = c.y;
                    px[2] = c.z;
                }
            }
            const int n = ++done;
            if (progress) {
                std::lock_guard<std::mutex> lock(progressMutex);
                progress(double(n) / tiles);
            }
        }
    });
    return img;
}

MarchStats RayMarcher::stats() const
{
    return {mImpl->rays.load(), mImpl->samples.load(), mImpl->early.load()};
}

void MarchSettings::validate() const
{
    if (!(step > 0.0) || !std::isfinite(step)) throw InputError("step must be a positive number of voxels");
    if (!(t_min >= 0.0 && t_min < 1.0)) throw InputError("t_min must be in [0, 1)");
}

openvdb::Vec3SGrid::Ptr bakeEmission(const GalaxyVolume& vol)
{
    vol.model.validate();
    auto grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    grid->setTransform(vol.density->transform().copy());
    grid->setName("emission");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->tree().topologyUnion(vol.density->tree());
    grid->tree().topologyUnion(vol.illumination->tree());
    grid->tree().voxelizeActiveTiles();
    const gx::GxModel model = vol.model.gxModel(vol.voxelSize());
    const gx::GxPTable ptable{vol.model.p_table.P.data(), int(vol.model.p_table.P.size())};
    openvdb::tree::LeafManager<openvdb::Vec3STree> leaves(grid->tree());
    leaves.foreach([&](openvdb::Vec3STree::LeafNodeType& leaf, size_t) {
        auto dAcc = vol.density->getConstAccessor();
        auto iAcc = vol.illumination->getConstAccessor();
        std::unique_ptr<openvdb::Vec3SGrid::ConstAccessor> cAcc;
        if (vol.star_color_map) cAcc = std::make_unique<openvdb::Vec3SGrid::ConstAccessor>(vol.star_color_map->getConstAccessor());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Coord ijk = it.getCoord();
            gx::vec3 j;
            if (cAcc) {
                const openvdb::Vec3s c = cAcc->getValue(vol.star_color_plane ? openvdb::Coord(ijk.x(), ijk.y(), 0) : ijk);
                j = gx::gx_source_tinted(ptable, dAcc.getValue(ijk), iAcc.getValue(ijk), gx::vec3(c.x(), c.y(), c.z()), model);
            } else {
                j = gx::gx_source(ptable, dAcc.getValue(ijk), iAcc.getValue(ijk), model);
            }
            it.setValue(openvdb::Vec3s(j.x, j.y, j.z));
        }
    });
    return grid;
}

} // namespace galaxy
