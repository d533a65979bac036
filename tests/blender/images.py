"""Image checks for the Blender tests (Debian's python3-openimageio and numpy):

    images.py relrms REF.exr TEST.exr MAX     # REF box-averaged down to TEST's size (Cycles averages each
                                              # pixel over its area); fails unless RMS(TEST-REF)/RMS(REF) <= MAX
    images.py compare A.exr B.exr             # prints mean RGB of B/A and the relative RMS (for reports)
    images.py centroids A.exr B.exr MAXPX     # per channel, the brightness centroids agree within MAXPX
"""
import sys

import numpy as np
import OpenImageIO as oiio


def load(f):
    buf = oiio.ImageBuf(f)
    if buf.has_error:
        sys.exit(f"{f}: {buf.geterror()}")
    a = buf.get_pixels(oiio.FLOAT)
    if a is None or a.size == 0:
        sys.exit(f"{f}: cannot read")
    return a[..., :3].astype(np.float64)


def down(a, shape):
    f = a.shape[0] // shape[0]
    if f * shape[0] != a.shape[0] or f * shape[1] != a.shape[1]:
        sys.exit(f"reference {a.shape[:2]} is not a multiple of {shape[:2]}")
    return a.reshape(shape[0], f, shape[1], f, 3).mean(axis=(1, 3))


def relrms(ref, test):
    return float(np.sqrt(((test - ref) ** 2).mean() / (ref ** 2).mean()))


def main(argv):
    cmd = argv[0]
    a, b = load(argv[1]), load(argv[2])
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        sys.exit("non-finite pixels")
    if cmd == "relrms":
        ref = down(a, b.shape)
        if not ref.max() > 0:
            sys.exit("the reference is black")
        r = relrms(ref, b)
        ratio = b.sum(axis=(0, 1)) / ref.sum(axis=(0, 1))
        print(f"relative RMS {r:.4f} (max {argv[3]}); test/ref brightness R {ratio[0]:.4f} G {ratio[1]:.4f} B {ratio[2]:.4f}")
        return 0 if r <= float(argv[3]) else 1
    if cmd == "compare":
        ref = down(a, b.shape) if a.shape != b.shape else a
        ratio = b.sum(axis=(0, 1)) / ref.sum(axis=(0, 1))
        print(f"B/A brightness R {ratio[0]:.3f} G {ratio[1]:.3f} B {ratio[2]:.3f}; B/R colour ratio change "
              f"{(ratio[2] / ratio[0]):.3f}; relative RMS {relrms(ref, b):.3f}")
        return 0
    if cmd == "centroids":
        worst = 0.0
        for c, name in enumerate("RGB"):
            cs = []
            for img in (a, b):
                w = img[..., c]
                if not w.sum() > 0:
                    sys.exit(f"channel {name} is black")
                y, x = np.mgrid[0:w.shape[0], 0:w.shape[1]] + 0.5
                cs.append(((w * x).sum() / w.sum(), (w * y).sum() / w.sum()))
            d = float(np.hypot(cs[0][0] - cs[1][0], cs[0][1] - cs[1][1]))
            worst = max(worst, d)
            print(f"{name}: ({cs[0][0]:.2f}, {cs[0][1]:.2f}) vs ({cs[1][0]:.2f}, {cs[1][1]:.2f}), {d:.2f} px")
        return 0 if worst <= float(argv[3]) else 1
    sys.exit(f"unknown command {cmd}")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
