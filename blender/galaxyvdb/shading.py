"""From a volume's metadata to the values of the two Cycles materials, in pure Python (no bpy).

Cycles' volume shaders, measured in Debian's Blender 3.4 (shared TOOLCHAIN notes): Volume Absorption
gives sigma_a = (1 - Color) * Density, Volume Scatter sigma_s = Color * Density, Volume Emission is a
radiance per unit length (not multiplied by density); with `render.space = 'OBJECT'` every value is
per VDB unit, i.e. per kpc (MODEL.md §1).

`match` reproduces MODEL.md exactly for a renderer that only does emission + absorption (Cycles with
volume bounces 0): per-channel extinction kappa_c = r_c * kappa_V from `density`, and the source
j_c of §4 from the baked `emission` grid (`galaxyvdb bake`). A shader colour is one factor per
channel while Density is one number, so kappa_c is split as Density = r_max * density and
Color = 1 - r_c / r_max, which keeps every colour in [0, 1].

`physical` lets Cycles' path tracer do the scattering our local model approximates with P(tau): the
stars emit j*_c = k * s_c * c_c(x) * L_ill(x) / l (k = "star_emission", default 1: a voxel of stars
glows with the light the file says arrives there), and the dust absorbs (1 - a) kappa_c and scatters
a kappa_c isotropically (the P table's phase function), with a the file's albedo.

The star-colour map c(x) (MODEL.md §2) is a grid attribute when a file holds it in 3D (`star_color_map`, files
written before the plane); Cycles reads no 2D grid, so a plane (`star_color_plane`, what recon writes) becomes an
image texture looked up at the shading point's (x, y) (`plane_texture`).
"""
from dataclasses import dataclass

MATERIALS = ("match", "physical")


@dataclass
class AbsorbScatter:
    density_scale: float  # multiplies the `density` grid
    absorption_color: tuple
    scatter_color: tuple  # (0, 0, 0) when the material does not scatter


def extinction_split(ratio):
    """Density scale and per-channel factors f_c in [0, 1] with f_c * scale = r_c."""
    r_max = max(ratio)
    if not r_max > 0:
        return 1.0, (0.0, 0.0, 0.0)
    return r_max, tuple(r / r_max for r in ratio)


def match_dust(meta):
    """Pure absorption with kappa_c = r_c kappa_V (the match material)."""
    scale, f = extinction_split(meta.extinction_ratio)
    return AbsorbScatter(scale, tuple(1.0 - x for x in f), (0.0, 0.0, 0.0))


def physical_dust(meta):
    """Absorption (1 - a) kappa_c plus isotropic scattering a kappa_c (the physical material)."""
    scale, f = extinction_split(meta.extinction_ratio)
    a = meta.albedo
    return AbsorbScatter(scale, tuple(1.0 - (1.0 - a) * x for x in f), tuple(a * x for x in f))


def physical_emission_color(meta, voxel_size, star_emission=1.0):
    """The factor that multiplies L_ill (and the star-colour map) for the physical stars' emission."""
    if not voxel_size > 0:
        raise ValueError("voxel size must be positive")
    return tuple(star_emission * s / voxel_size for s in meta.star_color)


def volume_settings(voxel_size, extent, step=1.0):
    """Blender volume and Cycles settings that render a galaxyvdb grid right (TOOLCHAIN notes):
    no clipping (the default 0.001 hides a thin disk's dust), full precision, object space, a step of
    `step` voxels, and enough steps to cross the whole grid (too few coarsen the march)."""
    if not (voxel_size > 0 and step > 0):
        raise ValueError("voxel size and step must be positive")
    crossing = extent / (voxel_size * step)
    return {
        "clipping": 0.0,
        "precision": "FULL",
        "space": "OBJECT",
        "step_size": voxel_size * step,
        "volume_step_rate": 1.0,
        "volume_max_steps": max(1024, int(2 * crossing) + 16),
    }


@dataclass
class PlaneTexture:
    rgba: object     # numpy float32 array (height, width, 4): Blender's pixel order, row 0 at the lowest y
    width: int
    height: int
    offset: tuple    # object-space (x, y, 0) that maps to uv (0, 0)
    scale: tuple     # uv per object-space unit along x and y (0 along z)


def plane_texture(grid):
    """The star-colour plane of a pyopenvdb Vec3SGrid (one voxel layer at index z = 0) as an image over its active
    index box, one pixel per voxel, and the mapping uv = (p - offset) * scale from object space.

    Cycles samples a grid's voxel i at object-space indexToWorld(i + 0.5) (the half-voxel shift import_volume
    compensates by moving the object) and a linearly interpolated image's pixel k at u = (k + 0.5) / width, so
    u = (p.x - indexToWorld(i0).x) / (width * l) puts each voxel where the grids put it; the image's bilinear
    interpolation is then the renderers' trilinear one on a plane."""
    import numpy

    (i0, j0, k0), (i1, j1, k1) = grid.evalActiveVoxelBoundingBox()
    if (k0, k1) != (0, 0):
        raise ValueError(f"grid '{grid.name}' must be one voxel layer at index z = 0 (it spans z {k0} to {k1})")
    w, h = i1 - i0 + 1, j1 - j0 + 1
    values = numpy.ones((w, h, 1, 3), dtype=numpy.float32)
    grid.copyToArray(values, ijk=(i0, j0, 0))
    rgba = numpy.ones((h, w, 4), dtype=numpy.float32)
    rgba[:, :, :3] = values[:, :, 0, :].transpose(1, 0, 2)
    l = grid.transform.voxelSize()[0]
    x0, y0, _ = grid.transform.indexToWorld((i0, j0, 0))
    return PlaneTexture(rgba, w, h, (x0, y0, 0.0), (1.0 / (w * l), 1.0 / (h * l), 0.0))
