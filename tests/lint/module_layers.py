#!/usr/bin/env python3
"""The library's layers (src/CMakeLists.txt): core/ includes only core/; image/ only core/ and image/; preprocess/
only those and itself. A project include of a module above is reported with its file and line.

    module_layers.py SRC_DIR
"""
import pathlib
import re
import sys

ALLOWED = {
    "core": {"core"},
    "image": {"core", "image"},
    "preprocess": {"core", "image", "preprocess"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"galaxy/([a-z_]+)/')


def main(src):
    bad = []
    for module, allowed in ALLOWED.items():
        for f in sorted((pathlib.Path(src) / "galaxy" / module).glob("*.[ch]*")):
            for n, line in enumerate(f.read_text().splitlines(), 1):
                m = INCLUDE.match(line)
                if m and m.group(1) not in allowed:
                    bad.append(f"{f.relative_to(src)}:{n}: {module}/ includes galaxy/{m.group(1)}/ (allowed: {', '.join(sorted(allowed))})")
    for b in bad:
        print(b)
    checked = sum(1 for m in ALLOWED for _ in (pathlib.Path(src) / "galaxy" / m).glob("*.[ch]*"))
    if checked == 0:
        print(f"no module files under {src}/galaxy: wrong folder?")
        return 1
    print(f"{checked} files of {', '.join(ALLOWED)} checked, {len(bad)} includes across the layers")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
