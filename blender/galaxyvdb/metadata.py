"""The file metadata of a galaxyvdb volume (MODEL.md §7) in pure Python (no bpy), for the add-on.

Blender exposes no VDB metadata, so the add-on reads it with pyopenvdb (Debian's python3-openvdb),
which returns a dict of floats, ints, strings and 3-tuples. `parse` turns that dict into a
`GalaxyMeta`, with the same defaults and checks as the C++ reader (src/galaxy/vdb/volume_io.cpp):
a missing model key falls back to MODEL.md's default and is reported in `warnings`, a malformed one
is an error.

    meta = read("galaxy.vdb")          # GalaxyMeta, or raises GalaxyVdbError naming the file
    meta.extinction_ratio              # (r_R, r_G, r_B)
"""
import math
import os
from dataclasses import dataclass, field

MODEL_VERSION = 1
REQUIRED_GRIDS = ("density", "illumination")


class GalaxyVdbError(ValueError):
    """A file the add-on cannot use, with a message that names the file and the problem."""


def _ccm89(lam_um, r_v):
    """A(lambda)/A(V) of Cardelli, Clayton & Mathis (1989), as src/galaxy/model does (MODEL.md §3)."""
    x = 1.0 / lam_um
    if x < 1.1:
        a, b = 0.574 * x ** 1.61, -0.527 * x ** 1.61
    else:
        y = x - 1.82
        a = 1 + 0.17699 * y - 0.50447 * y**2 - 0.02427 * y**3 + 0.72085 * y**4 + 0.01979 * y**5 - 0.77530 * y**6 + 0.32999 * y**7
        b = 1.41338 * y + 2.28305 * y**2 + 1.07233 * y**3 - 5.38434 * y**4 - 0.62251 * y**5 + 5.30260 * y**6 - 2.09002 * y**7
    return a + b / r_v


@dataclass
class GalaxyMeta:
    path: str = ""
    length_unit: str = "kpc"
    albedo: float = 0.6
    r_v: float = 3.1
    wavelengths_um: tuple = (0.65, 0.55, 0.45)
    extinction_ratio: tuple = ()
    star_color: tuple = (1.0, 1.0, 1.0)
    direct_emission: float = 0.0
    p_table_tau_max: float = 10.0
    p_table: list = field(default_factory=list)
    provenance: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def p_of(self, tau):
        """P(tau) by linear interpolation in the table, tau clamped to [0, tau_max] (MODEL.md §6)."""
        n = len(self.p_table)
        if n < 2:
            return 0.0
        u = min(max(tau, 0.0), self.p_table_tau_max) / self.p_table_tau_max * (n - 1)
        i = min(int(u), n - 2)
        f = u - i
        return self.p_table[i] * (1 - f) + self.p_table[i + 1] * f


def _number(md, key, default, meta, src):
    if key not in md:
        meta.warnings.append(f"metadata '{key}' missing: using {default}")
        return default
    v = md[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise GalaxyVdbError(f"{src}: invalid model metadata: '{key}' must be a finite number, got {v!r}")
    return float(v)


def _vec3(md, key, default, meta, src):
    if key not in md:
        meta.warnings.append(f"metadata '{key}' missing: using {tuple(default)}")
        return tuple(default)
    v = md[key]
    if not (isinstance(v, (tuple, list)) and len(v) == 3 and all(isinstance(c, (int, float)) and math.isfinite(c) for c in v)):
        raise GalaxyVdbError(f"{src}: invalid model metadata: '{key}' must be a vec3 of finite numbers, got {v!r}")
    return tuple(float(c) for c in v)


def parse(md, src="volume"):
    """GalaxyMeta from a pyopenvdb metadata dict; raises GalaxyVdbError for a malformed or foreign file."""
    if "model_version" not in md and "albedo" not in md and "galaxyvdb_version" not in md:
        raise GalaxyVdbError(f"{src}: not a galaxyvdb volume (no galaxyvdb metadata: model_version, albedo, ...)")
    meta = GalaxyMeta(path=src)
    version = md.get("model_version", MODEL_VERSION)
    if version != MODEL_VERSION:
        raise GalaxyVdbError(f"{src}: model_version {version} is not supported (this add-on reads {MODEL_VERSION})")
    meta.length_unit = str(md.get("length_unit", "kpc"))
    meta.albedo = _number(md, "albedo", 0.6, meta, src)
    if not (0.0 < meta.albedo <= 1.0):
        raise GalaxyVdbError(f"{src}: invalid model metadata: albedo must be in (0, 1], got {meta.albedo}")
    meta.r_v = _number(md, "r_v", 3.1, meta, src)
    meta.wavelengths_um = _vec3(md, "wavelengths_um", (0.65, 0.55, 0.45), meta, src)
    meta.extinction_ratio = _vec3(md, "extinction_ratio", tuple(_ccm89(l, meta.r_v) for l in meta.wavelengths_um), meta, src)
    meta.star_color = _vec3(md, "star_color", (1.0, 1.0, 1.0), meta, src)
    meta.direct_emission = _number(md, "direct_emission", 0.0, meta, src)
    meta.p_table_tau_max = _number(md, "p_table_tau_max", 10.0, meta, src)
    for key, v in (("extinction_ratio", meta.extinction_ratio), ("star_color", meta.star_color)):
        if any(c < 0 for c in v):
            raise GalaxyVdbError(f"{src}: invalid model metadata: '{key}' must be >= 0, got {v}")
    if meta.direct_emission < 0:
        raise GalaxyVdbError(f"{src}: invalid model metadata: direct_emission must be >= 0")
    if "p_table" in md:
        try:
            meta.p_table = [float(x) for x in str(md["p_table"]).split(",")]
        except ValueError:
            raise GalaxyVdbError(f"{src}: invalid model metadata: 'p_table' is not a comma-separated list of numbers") from None
        if len(meta.p_table) < 2 or not all(math.isfinite(p) and 0 <= p <= 1 for p in meta.p_table):
            raise GalaxyVdbError(f"{src}: invalid model metadata: 'p_table' needs >= 2 finite entries in [0, 1]")
    else:
        meta.warnings.append("metadata 'p_table' missing: P(tau) unknown (bake the emission with galaxyvdb bake)")
    known = {"model_version", "length_unit", "albedo", "r_v", "wavelengths_um", "extinction_ratio", "star_color",
             "direct_emission", "p_table_tau_max", "p_table"}
    meta.provenance = {k: v for k, v in md.items() if k not in known}
    return meta


def _pyopenvdb():
    try:
        import pyopenvdb
    except ImportError:
        raise GalaxyVdbError("python3-openvdb is missing: Blender exposes no VDB metadata; install it "
                             "(apt-get install python3-openvdb) in the Python that Blender uses") from None
    return pyopenvdb


def read(path):
    """The metadata of the VDB at `path` (pyopenvdb); GalaxyVdbError for a missing, unreadable or foreign file."""
    if not os.path.isfile(path):
        raise GalaxyVdbError(f"{path}: no such file")
    vdb = _pyopenvdb()
    try:
        md = vdb.readMetadata(path)
    except Exception as e:  # pyopenvdb raises plain RuntimeError/IOError with OpenVDB's text
        raise GalaxyVdbError(f"{path}: cannot read as VDB ({e}); the file may be truncated or corrupt") from None
    return parse(dict(md), path)
