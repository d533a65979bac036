#!/usr/bin/env bash
# Every galaxyvdb command the README shows runs: the lines of its ```sh/```bash
# code blocks that start with `galaxyvdb ` (or build/src/galaxyvdb), and inline `galaxyvdb SUB INPUT ...`
# examples, run in README order in one scratch folder at small sizes: --width/--height divided by 32
# (at least 16), fly-by frame counts and rates divided by 200 (frame k becomes 1 + (k-1)/200, so frame
# ranges keep their meaning), recon at --quality draft, synth at --resolution 32 with a small P table. Placeholders: g.vdb / IN.vdb is a small synthetic
# galaxy, DIR a folder, OUT.exr a file; tests/ and pipeline/ are the repository's.
# A fly-by split across machines (commands marked `# machine N` writing one folder) is also run machine by
# machine in separate folders: their frames must not overlap and together make the whole sequence.
# Skipped, each with its reason: subcommands this binary does not have (`galaxyvdb --help`), the window
# of `view` (no --headless), Blender and Slurm commands where those are not installed.
# Usage: readme_commands_tests.sh GALAXYVDB SCRATCH_DIR [README]
set -u
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1"); dir=$2
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
readme=$(realpath "${3:-$src/README.md}")
rm -rf "$dir"; mkdir -p "$dir/bin"; cd "$dir" || exit 1
ln -s "$bin" bin/galaxyvdb
ln -s "$src/tests" tests; ln -s "$src/pipeline" pipeline
"$bin" synth -o g.vdb --resolution 32 --table-photons 2000 >/dev/null 2>&1 || { echo "FAIL: synth"; exit 1; }
cp g.vdb IN.vdb
PATH="$dir/bin:$PATH" "$bin" --help > help.txt 2>&1
PATH="$dir/bin:$PATH" exec python3 - "$readme" help.txt <<'PY'
import glob, os, re, shlex, shutil, subprocess, sys

readme, help_file = sys.argv[1], sys.argv[2]
subcommands = set(re.findall(r"^  ([a-z][a-z-]*) ", open(help_file).read().split("Subcommands:")[-1], re.M))
text = open(readme).read()

# ---- extraction: (line, block id, command, comment) ----
commands, block, lang, pending = [], 0, None, ""
for no, line in enumerate(text.splitlines(), 1):
    if line.startswith("```"):
        lang = None if lang is not None else (line[3:].strip() or "text")
        block += 1
        continue
    if lang in ("sh", "bash", "shell", "console"):
        body = pending + line.strip()
        if body.endswith("\\"):
            pending = body[:-1] + " "
            continue
        pending = ""
        body = re.sub(r"^\$ ", "", body)
        cmd, _, comment = body.partition(" #")
        if re.match(r"(build/src/)?galaxyvdb [a-z]", cmd):
            commands.append((no, block, cmd.strip(), comment.strip()))
    elif lang is None:
        for m in re.finditer(r"`(galaxyvdb ([a-z-]+) ([^`-][^`]*))`", line):
            # Placeholders (<X>, [OPTIONS], "...", a $VARIABLE of a job script) are prose, not commands.
            if not any(t in m.group(3) for t in ("<", "[", "...", "$")) and " -" in m.group(3):
                commands.append((no, -no, m.group(1), ""))

# ---- small sizes ----
def frame(k): return str(1 + (int(k) - 1) // 200)
def small(cmd):
    w = shlex.split(cmd)
    w[0] = "galaxyvdb"
    out, i = [], 0
    fisheye = "fisheye" in w
    while i < len(w):
        a = w[i]
        nxt = w[i + 1] if i + 1 < len(w) else None
        if a in ("--width", "--height") and nxt:
            out += [a, str(max(16, int(nxt) // 32))]; i += 2; continue
        if w[1] in ("flyby", "view") and a == "--fps" and nxt:
            out += [a, repr(float(nxt) / 200)]; i += 2; continue
        if a == "--frames" and nxt:
            out += [a, str(max(2, int(nxt) // 200))]; i += 2; continue
        if a in ("--start", "--end") and nxt:
            out += [a, frame(nxt)]; i += 2; continue
        if w[1] == "synth" and a == "--resolution" and nxt:
            out += [a, "32"]; i += 2; continue
        if a == "--quality" and nxt:
            out += [a, "draft"]; i += 2; continue
        out.append({"IN.vdb": "g.vdb", "DIR": "readme_dir", "OUT.exr": "out.exr"}.get(a, a)); i += 1
    if w[1] == "flyby" and "--width" not in out:
        out += ["--width", "40", "--height", "24"] if not fisheye else ["--width", "32", "--height", "32"]
    if w[1] == "synth" and "--table-photons" not in out:
        out += ["--table-photons", "2000"]
    if w[1] == "recon" and "--quality" not in out:
        out += ["--quality", "draft"]
    return out

def skip_reason(words):
    sub = words[1]
    if sub not in subcommands: return "no subcommand '%s' in this binary's --help" % sub
    if sub == "view" and "--headless" not in words: return "opens a window"
    if sub in ("blender", "bake") and not shutil.which("blender"): return "needs Blender, not installed"
    if any("slurm" in x for x in words) and not shutil.which("sbatch"): return "needs Slurm, not installed"
    return None

def run(words, cwd="."):
    # As the shell would: a word with a wildcard becomes the files it matches.
    words = [x for w in words for x in (sorted(os.path.relpath(g, cwd) for g in glob.glob(os.path.join(cwd, w)))
                                          if re.search(r"[*?[]", w) and glob.glob(os.path.join(cwd, w)) else [w])]
    r = subprocess.run(words, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
    return r.returncode, r.stdout

passed = failed = skipped = 0
def report(ok, what, detail=""):
    global passed, failed
    if ok: passed += 1
    else:
        failed += 1
        print("FAIL: " + what + ("\n" + detail.strip() if detail else ""))

for no, blk, cmd, comment in commands:
    words = small(cmd)
    why = skip_reason(words)
    if why:
        skipped += 1
        print("skipped README line %d (%s): %s" % (no, why, cmd))
        continue
    rc, log = run(words)
    report(rc == 0, "README line %d: %s\n  ran: %s" % (no, cmd, shlex.join(words)), log)

# ---- a fly-by split across machines: disjoint ranges that make the whole ----
groups = {}
for no, blk, cmd, comment in commands:
    words = small(cmd)
    if words[1] != "flyby" or skip_reason(words) or "-o" not in words: continue
    groups.setdefault((blk, words[words.index("-o") + 1]), []).append((no, words, comment))
for (blk, out), group in groups.items():
    if not any("machine" in c for _, _, c in group): continue
    report(len(group) >= 2, "README block at line %d: a split fly-by shows every machine's command" % group[0][0])
    seen, whole_words = {}, None
    for no, words, _ in group:
        m = "split_%d" % no
        shutil.rmtree(m, ignore_errors=True); os.makedirs(m)
        os.symlink(os.path.abspath("g.vdb"), m + "/g.vdb")
        rc, log = run(words, cwd=m)
        report(rc == 0, "machine of README line %d" % no, log)
        frames = sorted(f for f in os.listdir(m + "/" + out) if f.startswith("frame_"))
        for f in frames:
            report(f not in seen, "README lines %s and %d both render %s (a split needs --start/--end ranges that do "
                   "not overlap)" % (seen.get(f), no, f))
            seen.setdefault(f, no)
        whole_words = [x for i, x in enumerate(words) if x not in ("--start", "--end") and
                       (i == 0 or words[i - 1] not in ("--start", "--end"))]
    shutil.rmtree("split_whole", ignore_errors=True); os.makedirs("split_whole")
    os.symlink(os.path.abspath("g.vdb"), "split_whole/g.vdb")
    rc, log = run(whole_words, cwd="split_whole")
    whole = sorted(f for f in os.listdir("split_whole/" + out) if f.startswith("frame_"))
    report(rc == 0 and sorted(seen) == whole,
           "README block at line %d: the machines together render the whole sequence (%d of %d frames)" %
           (group[0][0], len(seen), len(whole)), log)

print("%d passed, %d failed, %d skipped" % (passed, failed, skipped))
sys.exit(1 if failed or passed == 0 else 0)
PY
