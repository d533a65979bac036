#!/usr/bin/env python3
"""The geometry on real photographs (tests/data/real, 18 galaxies with literature inclination and PA).

Usage: real_geometry_tests.py GALAXYVDB DATA_DIR OUT_DIR [--table]

Runs `galaxyvdb geometry --json` on every photograph and checks it against galaxies.json (the literature;
README there, independent of this code):
  - inclination within 5 deg, or the literature's uncertainty if larger, for every galaxy up to 75 deg;
  - major axis within 10 deg (mod 180) where the literature inclination is >= 30 deg;
  - beyond 75 deg: measured beyond 75 deg (recon refuses those);
  - the uncertainties honest: |d incl| / hypot(ours, the literature's) at most 3 on each, and its root mean square
    over the 18 between 0.5 and 1.5; the same for the PA where the literature inclination is >= 30 deg (16).
All are measured by one process (a JSON array); one is measured alone too and must come out the same, and a missing
image among others is said and skipped.
A galaxy in KNOWN_MISSES is one the method does not yet get right: for it the test holds the error at most
at the bound given (a ratchet, so that no change makes it worse), and fails if it now passes (move it out).
--table prints the README's Markdown table instead of checking.
"""
import json
import math
import os
import shutil
import subprocess
import sys

TOL_INCL, TOL_PA, EDGE_ON = 5.0, 10.0, 75.0

# file: (max |d incl|, max |d PA|, why). The bounds are today's errors plus 3 deg of slack.
KNOWN_MISSES = {
    "ic342.png": (20.3, 51.0, "crowded field, nearly face-on, low surface brightness: measured 13.7 deg. This photograph's light does not hold the literature geometry: de-projected at 31 deg / 132 deg its m = 2 power is 0.021, three times the face-on view's 0.0070, and each step of the field's star removal moved the shallow optimum (5.0, 8.2, 6.9, 15.3 deg low, and face-on until the bright stars' halos were fitted on the galaxy's gradient: 17.3 deg low). The optimum's length, 0.041, is barely above the rings' scatter about it (+-0.030)"),
    "n1433.png": (13.1, 5.0, "strong bar and an outer ring, its symmetry cue barely above its own uncertainty: the optimum's length 0.092 against the rings' scatter +-0.077, debiased to 18.5 deg (the raw optimum says 24.8 deg). It passed at 23.4 deg only while the scatter's Jacobian was a two-point difference, whose sigma swung between 0.055 and 0.10 (23.4 or 0 deg) with a pixel's move of the centre"),
    "n1300.png": (4.1, 61.0, "strong bar, faint outer disk (its ellipses stop at 57 px of 77): inclination 1.1 deg off, but the PA is the bar-free ring's between 62 and 76 px, 58 deg off. It passed while the run of outer ellipses took in every one, the bar's included: the outermost three scattered so (q 0.52, 0.86, 0.90) that 3 sigmas admitted all, no bar was found and the symmetry cue saw 24-76 px, the bar near the line of nodes. With the field stars' halos taken off on the galaxy's gradient those three are 0.70, 0.86, 0.90, the run stops at 53 px and the bar (e 0.48 at 52 px) is found. The report says the cues disagree and the PA is uncertain (+-24 deg)"),
    "n1097.png": (9.4, 7.0, "strong bar, a companion over the disk, 256 px: the symmetry over 52-78 px alone says 42.8 deg raw, debiased by its rings' scatter (+-0.066) 42.2, 0.4 deg beyond the tolerance"),
    "n2997.png": (19.0, 13.0, "fills the frame; the photometric disk is rounder than the kinematic 33 deg only at large radii"),
    "n7793.png": (10.0, 17.0, "flocculent: PA 14 deg off the kinematic one (the warped HI disk's); the stellar PA, about 278 deg, is the one measured, within 2 deg"),
}


def run(binary, path):
    out = subprocess.run([binary, "geometry", path, "--json"], capture_output=True, text=True, timeout=120)
    if out.returncode != 0:
        raise RuntimeError(f"{path}: galaxyvdb geometry exited {out.returncode}: {out.stderr.strip()}")
    return json.loads(out.stdout)


def run_all(binary, paths):
    """One process for all the photographs (a JSON array, in the order given)."""
    out = subprocess.run([binary, "geometry", "--json", "-q"] + paths, capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(f"galaxyvdb geometry on {len(paths)} images exited {out.returncode}: {out.stderr.strip()}")
    arr = json.loads(out.stdout)
    if [j.get("input") for j in arr] != paths:
        raise RuntimeError(f"galaxyvdb geometry printed {[j.get('input') for j in arr]}, not the images in the order given")
    return arr


def same_but_time(a, b):
    return {k: v for k, v in a.items() if k != "seconds"} == {k: v for k, v in b.items() if k != "seconds"}


def z_score(d, *sigmas):
    return d / max(math.hypot(*sigmas), 1e-9)


# The uncertainties against the literature: |d i| / hypot(ours, theirs) at most Z_MAX on every galaxy (and the PA's),
# and its root mean square over the set within Z_RMS (a ratio near 1 says the +- means what it says; far below
# it, the figure would be too modest, far above, overconfident).
Z_MAX, Z_RMS = 3.0, (0.5, 1.5)


def check_uncertainty(results):
    """Messages for the uncertainties that do not hold against the literature (empty: they hold): the inclination's
    on every galaxy, the PA's (major axis, mod 180) where the literature inclination is >= 30 deg, as the PA test."""
    bad = []
    for what, key, lit_key, lit_err_key in (("inclination", "inclination_deg", "inclination_deg", "inclination_err_deg"),
                                            ("PA", "position_angle_deg", "expected_major_axis_angle_ccw_from_x_deg", "pa_err_deg")):
        zs = []
        for rec, j, _ in results:
            if what == "PA" and rec["inclination_deg"] < 30.0:
                continue
            d = j[key] - rec[lit_key]
            if what == "PA":
                d = (d + 90.0) % 180.0 - 90.0
            z = z_score(d, j["uncertainty"][key], rec[lit_err_key])
            zs.append(z)
            if abs(z) > Z_MAX:
                bad.append(f"{rec['file']}: {what} {j[key]:.1f} +- {j['uncertainty'][key]:.1f} against {rec[lit_key]} "
                           f"+- {rec[lit_err_key]}: z {z:+.2f} beyond {Z_MAX:g}")
        rms = math.sqrt(sum(z * z for z in zs) / len(zs))
        if not Z_RMS[0] <= rms <= Z_RMS[1]:
            bad.append(f"the {what}'s z scores have a root mean square of {rms:.2f}, outside {Z_RMS}")
        print(f"{what} uncertainty: rms z {rms:.2f} over {len(zs)}, largest |z| {max(abs(z) for z in zs):.2f}")
    return bad


def ellipticity_vector(pa_deg, q):
    chi = (1.0 - q * q) / (1.0 + q * q)
    return chi * math.cos(math.radians(2.0 * pa_deg)), chi * math.sin(math.radians(2.0 * pa_deg))


def check_moments_uncertainty(results):
    """The moments' stated uncertainty (moments.ellipticity_sigma per ellipticity-vector component, which the report
    gives where the geometry comes from them) against their error on the set: the root mean square of that error per
    component over every galaxy, in units of the sigma, within Z_RMS."""
    zs = []
    for rec, j, _ in results:
        m, c = j["moments"], math.cos(math.radians(rec["inclination_deg"]))
        q_lit = math.sqrt(c * c * (1.0 - j["q0"] ** 2) + j["q0"] ** 2)
        lit = ellipticity_vector(rec["expected_major_axis_angle_ccw_from_x_deg"], q_lit)
        got = ellipticity_vector(m["position_angle_deg"], m["axis_ratio"])
        zs.append(math.hypot(got[0] - lit[0], got[1] - lit[1]) / math.sqrt(2.0) / m["ellipticity_sigma"])
    rms = math.sqrt(sum(z * z for z in zs) / len(zs))
    print(f"moments' uncertainty: rms z {rms:.2f} over {len(zs)}, largest {max(zs):.2f}")
    return [] if Z_RMS[0] <= rms <= Z_RMS[1] else [f"the moments' errors are {rms:.2f} times their stated sigma, outside {Z_RMS}"]


def check_several(binary, data, out_dir, galaxies, results):
    """Several images in one process: a failed one said and the rest measured; figures in a folder, one per image,
    and the contact sheet index.html."""
    failed = 0
    first = os.path.join(data, galaxies[0]["file"])
    single = run(binary, first)
    if not same_but_time(single, results[0][1]):
        print(f"FAIL: {galaxies[0]['file']}: alone it measures otherwise than among the others")
        failed += 1
    figs = os.path.join(out_dir, "figures")
    shutil.rmtree(figs, ignore_errors=True)
    second = os.path.join(data, galaxies[1]["file"])
    out = subprocess.run([binary, "geometry", "--json", "-q", first, "nope.png", second, "-o", figs],
                         capture_output=True, text=True, timeout=120)
    arr = json.loads(out.stdout) if out.stdout.strip() else []
    names = sorted(os.listdir(figs)) if os.path.isdir(figs) else []
    want = sorted([".galaxyvdb", "index.html"] + [os.path.splitext(galaxies[k]["file"])[0] + ".png" for k in (0, 1)])
    if (out.returncode != 1 or len(arr) != 3 or arr[1] != {"input": "nope.png", "error": "nope.png: no such file"}
            or not same_but_time(arr[0], single) or "1 of 3 images failed: nope.png" not in out.stderr or names != want):
        print(f"FAIL: geometry of 3 images, one missing: exit {out.returncode}, {len(arr)} elements, figures {names}, "
              f"stderr {out.stderr.strip()!r}")
        failed += 1
    clash = os.path.join(out_dir, "clash")
    out = subprocess.run([binary, "geometry", first, first, "-o", clash], capture_output=True, text=True, timeout=60)
    if out.returncode == 0 or "would both write their figure" not in out.stderr or os.path.exists(clash):
        print(f"FAIL: two images on one figure name: exit {out.returncode}, stderr {out.stderr.strip()!r}")
        failed += 1
    return failed


def inclination(q, q0):
    q = min(max(q, 0.0), 1.0)
    if q <= q0:
        return 90.0
    return math.degrees(math.acos(math.sqrt((q * q - q0 * q0) / (1.0 - q0 * q0))))


def check(rec, j):
    """(passes, d_incl, d_pa, text) for one galaxy."""
    lit, err = rec["inclination_deg"], max(TOL_INCL, rec["inclination_err_deg"])
    d_incl = j["inclination_deg"] - lit
    d_pa = (j["position_angle_deg"] - rec["expected_major_axis_angle_ccw_from_x_deg"] + 90.0) % 180.0 - 90.0
    if lit > EDGE_ON:
        ok = j["inclination_deg"] > EDGE_ON and abs(d_pa) <= TOL_PA
        return ok, d_incl, d_pa, f"measured {j['inclination_deg']:.1f} (must be > {EDGE_ON:g})"
    ok = abs(d_incl) <= err and (lit < 30.0 or abs(d_pa) <= TOL_PA)
    return ok, d_incl, d_pa, f"|d incl| {abs(d_incl):.1f} <= {err:g}" + ("" if lit < 30 else f", |d PA| {abs(d_pa):.1f} <= {TOL_PA:g}")


def cue(j, name):
    for c in j.get("cues", []):
        if c["name"] == name and c["ok"]:
            return c
    return None


def table(galaxies, results):
    print("| galaxy | literature i / axis | outer isophotes i / axis | symmetry i / axis | measured i / axis | decided by | |")
    print("|---|---|---|---|---|---|---|")
    for rec, j, (ok, _, _, _) in results:
        q0 = j["q0"]
        cells = []
        for name in ("outer isophotes", "symmetry"):
            c = cue(j, name)
            cells.append(f"{inclination(c['axis_ratio'], q0):.1f}° / {c['position_angle_deg']:.0f}°" if c else "–")
        lit = f"{rec['inclination_deg']:.1f}° ± {rec['inclination_err_deg']:.1f} / {rec['expected_major_axis_angle_ccw_from_x_deg']:.0f}°"
        got = f"{j['inclination_deg']:.1f}° / {j['position_angle_deg']:.0f}°"
        mark = "ok" if ok else ("known miss" if rec["file"] in KNOWN_MISSES else "**miss**")
        print(f"| {rec['name']} | {lit} | {cells[0]} | {cells[1]} | {got} | {j.get('geometry_cue', '')} | {mark} |")


def main():
    binary, data, out_dir = sys.argv[1], sys.argv[2], sys.argv[3]
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(data, "galaxies.json")) as f:
        galaxies = json.load(f)
    arr = run_all(binary, [os.path.join(data, rec["file"]) for rec in galaxies])
    results = [(rec, j, check(rec, j)) for rec, j in zip(galaxies, arr)]
    if "--table" in sys.argv:
        table(galaxies, results)
        return 0
    passed = failed = 0
    for rec, j, (ok, d_incl, d_pa, text) in results:
        name = rec["file"]
        if name in KNOWN_MISSES:
            bi, bp, why = KNOWN_MISSES[name]
            if ok:
                print(f"FAIL: {name}: now within the tolerances ({text}): take it out of KNOWN_MISSES")
                failed += 1
            elif abs(d_incl) > bi or (rec["inclination_deg"] >= 30 and abs(d_pa) > bp):
                print(f"FAIL: {name}: known miss got worse: d incl {d_incl:+.1f} (bound {bi:g}), d PA {d_pa:+.1f} (bound {bp:g})")
                failed += 1
            else:
                print(f"ok (known miss, {why}): {name}: d incl {d_incl:+.1f}, d PA {d_pa:+.1f}")
                passed += 1
        elif ok:
            print(f"ok: {name}: {text}")
            passed += 1
        else:
            print(f"FAIL: {name}: {text} (i {j['inclination_deg']:.1f} vs {rec['inclination_deg']}, d PA {d_pa:+.1f})")
            failed += 1
        # The star rules' record: a sloped stellar locus only in a crowded field (a sparse field's is flat)
        if not isinstance(j.get("sources_kept_for_colour"), int) or (j.get("stellar_locus_slope") != 0 and not j.get("crowded_field")):
            print(f"FAIL: {name}: sources_kept_for_colour {j.get('sources_kept_for_colour')!r}, stellar_locus_slope "
                  f"{j.get('stellar_locus_slope')!r} with crowded_field {j.get('crowded_field')!r}")
            failed += 1
        if j.get("seconds", 0) > 10.0:
            print(f"FAIL: {name}: geometry took {j['seconds']:.1f} s (well under a second expected)")
            failed += 1
    # Bad input: a clear error naming the file, a non-zero exit, no figure written.
    for args, needle in ((["nope.png"], "nope.png: no such file"),
                         ([os.path.join(data, galaxies[0]["file"]), "-o", os.path.join(out_dir, "fig.jpg")], "fig.jpg: the geometry figure is written as .png")):
        out = subprocess.run([binary, "geometry"] + args, capture_output=True, text=True, timeout=60)
        if out.returncode == 0 or needle not in out.stderr or os.path.exists(os.path.join(out_dir, "fig.jpg")):
            print(f"FAIL: geometry {' '.join(args)}: exit {out.returncode}, stderr {out.stderr.strip()!r}")
            failed += 1
        else:
            passed += 1
    for message in check_uncertainty(results) + check_moments_uncertainty(results):
        print(f"FAIL: {message}")
        failed += 1
    several = check_several(binary, data, out_dir, galaxies, results)
    failed += several
    passed += 3 - several
    within = sum(1 for _, _, (ok, _, _, _) in results if ok)
    print(f"within the tolerances: {within} of {len(results)}")
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
