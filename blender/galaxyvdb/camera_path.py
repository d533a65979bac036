"""galaxyvdb camera paths in pure Python (no bpy): the format of src/galaxy/path/camera_path.h and
README "Camera paths", for the Blender add-on and scripts. Same interpolation as the C++ library
(centripetal Catmull-Rom for position and look_at, uniform for up, monotone cubic for fov, loops
wrap, ends hold), so a Blender camera keyed from it follows `galaxyvdb flyby`'s camera.

    from galaxyvdb import camera_path as gcp
    path = gcp.load("fly/path.json")
    pose = gcp.evaluate(path, 2.5)   # {"time", "position", "look_at", "up", "fov"}

    python3 blender/galaxyvdb/camera_path.py fly/path.json 0 2.5 5    # poses as JSON lines
"""
import json
import math
import sys


class PathError(ValueError):
    pass


def _vec(k, key, where, src):
    v = k[key]
    if not (isinstance(v, list) and len(v) == 3 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)):
        raise PathError(f"{src}: {where}: '{key}' must be an array of 3 numbers")
    if not all(math.isfinite(c) for c in v):
        raise PathError(f"{src}: {where}: position, look_at, up and fov must be finite")
    return [float(c) for c in v]


def parse(text, src="camera path"):
    try:
        j = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(PathError(f"{src}: bad JSON: {c}")))
    except json.JSONDecodeError as e:
        raise PathError(f"{src}: bad JSON: {e}") from None
    if not isinstance(j, dict) or "keyframes" not in j:
        raise PathError(f"{src}: missing key 'keyframes'")
    keys = []
    for i, k in enumerate(j["keyframes"]):
        where = f"keyframe {i}"
        for key in ("time", "position", "look_at"):
            if key not in k:
                raise PathError(f"{src}: {where}: missing key '{key}'")
        keys.append({"time": float(k["time"]), "position": _vec(k, "position", where, src),
                     "look_at": _vec(k, "look_at", where, src),
                     "up": _vec(k, "up", where, src) if "up" in k else [0.0, 0.0, 1.0],
                     "fov": float(k.get("fov", -1.0))})
    if len(keys) < 2:
        raise PathError(f"{src}: a camera path needs at least 2 keyframes, got {len(keys)}")
    for i in range(1, len(keys)):
        if not keys[i]["time"] > keys[i - 1]["time"]:
            raise PathError(f"{src}: keyframe {i}: times must increase strictly")
    return {"name": j.get("name", ""), "loop": bool(j.get("loop", False)), "keyframes": keys}


def load(filename):
    with open(filename, encoding="utf-8") as f:
        return parse(f.read(), filename)


def _sub(a, b): return [x - y for x, y in zip(a, b)]
def _len(a): return math.sqrt(sum(x * x for x in a))
def _lin(a, wa, b, wb, d): return [(x * wa + y * wb) / d for x, y in zip(a, b)]


def _catmull_rom(p0, p1, p2, p3, u, alpha):
    l12 = _len(_sub(p2, p1))
    if not l12 > 0.0:
        return list(p1)
    if not _len(_sub(p1, p0)) > 1e-12 * l12:
        p0 = [2 * a - b for a, b in zip(p1, p2)]
    if not _len(_sub(p3, p2)) > 1e-12 * l12:
        p3 = [2 * a - b for a, b in zip(p2, p1)]
    if u <= 0.0:
        return list(p1)
    if u >= 1.0:
        return list(p2)
    t0 = 0.0
    t1 = t0 + _len(_sub(p1, p0)) ** alpha
    t2 = t1 + l12 ** alpha
    t3 = t2 + _len(_sub(p3, p2)) ** alpha
    t = t1 + u * (t2 - t1)
    a1 = _lin(p0, t1 - t, p1, t - t0, t1 - t0)
    a2 = _lin(p1, t2 - t, p2, t - t1, t2 - t1)
    a3 = _lin(p2, t3 - t, p3, t - t2, t3 - t2)
    b1 = _lin(a1, t2 - t, a2, t - t0, t2 - t0)
    b2 = _lin(a2, t3 - t, a3, t - t1, t3 - t1)
    return _lin(b1, t2 - t, b2, t - t1, t2 - t1)


def _fov_tangent(k, i):
    n = len(k)
    sec = lambda a: (k[a + 1]["fov"] - k[a]["fov"]) / (k[a + 1]["time"] - k[a]["time"])
    if i == 0:
        return sec(0)
    if i == n - 1:
        return sec(n - 2)
    d0, d1 = sec(i - 1), sec(i)
    if d0 * d1 <= 0.0:
        return 0.0
    m = 0.5 * (d0 + d1)
    return math.copysign(min(abs(m), 3 * abs(d0), 3 * abs(d1)), m)


def frame_time(path, k, frames, fps=0.0):
    """Time of frame k (1-based) of `frames`, as `galaxyvdb flyby` spaces them (src/galaxy/path/flyby.h):
    start + (k-1)/fps with fps > 0; else evenly over the path, (k-1)/(frames-1) x duration, or for a
    loop (k-1)/frames x duration so the sequence repeats seamlessly; one frame: the start."""
    if frames < 1 or not 1 <= k <= frames:
        raise PathError(f"frame {k} is outside 1..{frames}")
    keys = path["keyframes"]
    start, duration = keys[0]["time"], keys[-1]["time"] - keys[0]["time"]
    if fps > 0:
        return start + (k - 1) / fps
    if frames == 1:
        return start
    return start + duration * (k - 1) / (frames if path["loop"] else frames - 1)


def evaluate(path, t):
    k, loop = path["keyframes"], path["loop"]
    n, start, end = len(k), k[0]["time"], k[-1]["time"]
    if loop and end > start:
        t = start + math.fmod(t - start, end - start)
        if t < start:
            t += end - start
    if not t > start:
        return dict(k[0])
    if not t < end:
        return dict(k[-1])
    i = max(j for j in range(n) if k[j]["time"] <= t)
    if t == k[i]["time"]:
        return dict(k[i])
    i0 = i - 1 if i > 0 else (n - 2 if loop else i)
    i3 = i + 2 if i + 2 < n else (1 if loop else i + 1)
    a, b = k[i], k[i + 1]
    dt = b["time"] - a["time"]
    u = (t - a["time"]) / dt
    cr = lambda key, alpha: _catmull_rom(k[i0][key], a[key], b[key], k[i3][key], u, alpha)
    up = cr("up", 0.0)
    up = [c / _len(up) for c in up] if _len(up) > 1e-9 else (a["up"] if u < 0.5 else b["up"])
    if a["fov"] < 0.0:
        fov = -1.0
    else:
        m0, m1 = _fov_tangent(k, i) * dt, _fov_tangent(k, i + 1) * dt
        u2, u3 = u * u, u * u * u
        fov = (2 * u3 - 3 * u2 + 1) * a["fov"] + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * b["fov"] + (u3 - u2) * m1
    return {"time": t, "position": cr("position", 0.5), "look_at": cr("look_at", 0.5), "up": up, "fov": fov}


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: camera_path.py PATH.json T [T...]")
    try:
        p = load(sys.argv[1])
    except (OSError, PathError) as e:
        sys.exit(f"galaxyvdb_camera_path: {e}")
    for arg in sys.argv[2:]:
        print(json.dumps(evaluate(p, float(arg))))
