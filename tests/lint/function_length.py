#!/usr/bin/env python3
"""Every function body in the given source folders is at most LIMIT lines (README, Layout), unless the line
just above its signature says why in a comment that starts `// long:`.

A brace-matching reader, not a C++ parser: comments and string and character literals are blanked first, then a
`{` opens a function body when the text before it (on its line or, for a brace on its own line, the line above)
ends a parameter list and is not a control statement, a type, a namespace or an initialiser. Lambdas and blocks
inside a function count toward that function.

usage: function_length.py LIMIT DIR [DIR ...]     exit 0: none too long; 1: the list of those that are."""
import os
import re
import sys

CONTROL = re.compile(r'^\s*(}\s*)?(if|for|while|switch|else|do|catch|try|namespace|struct|class|enum|union)\b')
EXTENSIONS = ('.cpp', '.h', '.glsl', '.frag', '.vert')


def blank(text):
    """The text with comments and literals replaced by spaces (line breaks kept, so line numbers stay)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i)); i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(')' + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c in '"\'':
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            out.append(c + ' ' * (j - i - 1) + c); i = j + 1
        else:
            out.append(c); i += 1
    return ''.join(out)


def opens_function(lines, row, col):
    before = lines[row][:col].rstrip()
    head = before if before.strip() else (lines[row - 1].rstrip() if row > 0 else '')
    if not head or CONTROL.match(head) or head.endswith(('=', ',', '(', '[', 'return')):
        return False
    head = re.sub(r'\b(const|override|noexcept|final|mutable)\b|->\s*[\w:<>,\s*&]+$', '', head).rstrip()
    return head.endswith(')') and not re.search(r'\]\s*\([^()]*\)\s*$', head)  # not a lambda


def long_functions(path, limit):
    raw = open(path, encoding='utf-8').read().split('\n')
    lines = blank('\n'.join(raw)).split('\n')
    found, depth, start, start_depth = [], 0, None, 0
    for row, line in enumerate(lines):
        for col, ch in enumerate(line):
            if ch == '{':
                if start is None and opens_function(lines, row, col):
                    start, start_depth = row, depth
                depth += 1
            elif ch == '}':
                depth -= 1
                if start is not None and depth == start_depth:
                    length = row - start + 1
                    sig = start if lines[start][:lines[start].find('{')].strip() else start - 1
                    above = raw[sig - 1].strip() if sig > 0 else ''
                    if length > limit and not above.startswith('// long:'):
                        found.append((path, sig + 1, length, raw[sig].strip()[:100]))
                    start = None
    return found


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    limit, found = int(argv[1]), []
    for top in argv[2:]:
        for root, _, files in os.walk(top):
            for f in sorted(files):
                if f.endswith(EXTENSIONS):
                    found += long_functions(os.path.join(root, f), limit)
    for path, line, length, sig in found:
        print(f'{path}:{line}: {length} lines (limit {limit}): {sig}')
    if found:
        print(f'{len(found)} function(s) longer than {limit} lines: split them into named stages, '
              'or say why above the signature in a comment starting "// long:"')
    return 1 if found else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
