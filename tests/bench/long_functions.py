"""Lists every Rust function longer than N lines outside test code (prints figures, asserts nothing):

    python tests/bench/long_functions.py [--max N] [PATH ...]

PATH is a file or a folder searched for *.rs; without one, the workspace's own code: src/,
fmu-pack/src and build.rs (run from the repository root). N defaults to 120. One line per
function longer than N: file:line (of the `fn`), length and name, longest first, then the count.

A function's length counts its lines from the line of `fn` to the line of its closing brace,
both included (its doc comment and attributes not). Braces are matched on the text with
comments (line, block, nested block), string literals (plain, byte, raw with any number of #)
and char literals blanked out, so a brace inside one of them does not count; a lifetime ('a)
is not taken for a char literal. A function declared without a body (a trait method ending
in `;`) and a function-pointer type (`fn(f64) -> f64`) are no functions here. A function
nested in another is listed on its own too (and counts in the outer one's length).

Test code is left out: files named tests.rs or error_tests.rs, files under a folder named
tests or benches, and any item (a module, a function) carrying #[cfg(test)] or #[test].
"""

import argparse
import re
import sys
from pathlib import Path

TEST_FILES = {"tests.rs", "error_tests.rs"}
TEST_DIRS = {"tests", "benches"}
DEFAULT_ROOTS = ["src", "fmu-pack/src", "build.rs"]


def blank(text):
    """The text with the contents of comments, strings and char literals replaced by spaces,
    newlines kept (so line numbers and the code's braces stay where they were)."""
    out = list(text)
    n = len(text)
    i = 0

    def wipe(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if c == "/" and text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            wipe(i, j)
            i = j
        elif c == "/" and text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            wipe(i, j)
            i = j
        elif c in "rb" and not (i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")) \
                and re.match(r'(br|r)#*"', text[i:i + 300]):
            # Raw string r"..", r#".."#, br".."; no escapes inside.
            m = re.match(r'(br|r)(#*)"', text[i:])
            close = '"' + m.group(2)
            j = text.find(close, i + m.end())
            j = n if j < 0 else j + len(close)
            wipe(i, j)
            i = j
        elif c == '"' or (c == "b" and text.startswith('b"', i)
                          and not (i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_"))):
            j = i + (2 if c == "b" else 1)
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            wipe(i, j + 1)
            i = j + 1
        elif c == "'":
            # A char literal ('x', '\n', '\u{7f}', b'x' by its quote) or a lifetime ('a).
            if text.startswith("\\", i + 1):
                j = i + 2
                while j < n and text[j] != "'":
                    j += 1
                wipe(i, j + 1)
                i = j + 1
            elif i + 2 < n and text[i + 2] == "'":
                wipe(i, i + 3)
                i += 3
            else:
                i += 1
        elif c.isalnum() or c == "_":
            # Skip a whole identifier, so the r of `for"` or the b of `sub"` is not a prefix.
            j = i
            while j < n and (text[j].isalnum() or text[j] == "_"):
                j += 1
            i = j
        else:
            i += 1
    return "".join(out)


def matching(code, open_at):
    """Index of the brace closing the one at open_at, in blanked code."""
    depth = 0
    for k in range(open_at, len(code)):
        if code[k] == "{":
            depth += 1
        elif code[k] == "}":
            depth -= 1
            if depth == 0:
                return k
    return len(code) - 1


def body_start(code, after):
    """Index of the `{` opening the body of an item whose header starts at after, or None for an
    item without a body (ends in `;` outside parentheses and brackets, as `[f64; 3]` is not)."""
    depth = 0
    for k in range(after, len(code)):
        ch = code[k]
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif ch == "{" and depth == 0:
            return k
        elif ch == ";" and depth == 0:
            return None
    return None


WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
TEST_ATTR = re.compile(r"#\[\s*(cfg\s*\(\s*test\s*\)|test)\s*\]")


def functions(text):
    """(name, first line, length in lines) of every function outside test items."""
    code = blank(text)
    line_of = [0] * (len(code) + 1)
    line = 1
    for k, ch in enumerate(code):
        line_of[k] = line
        if ch == "\n":
            line += 1
    line_of[len(code)] = line

    # Ranges of test items: from the attribute to the end of the item it marks.
    skipped = []
    for m in TEST_ATTR.finditer(code):
        start = body_start(code, m.end())
        if start is None:
            continue
        skipped.append((m.start(), matching(code, start)))

    def in_test(pos):
        return any(a <= pos <= b for a, b in skipped)

    found = []
    for m in WORD.finditer(code):
        if m.group() != "fn":
            continue
        after = m.end()
        while after < len(code) and code[after].isspace():
            after += 1
        name = WORD.match(code, after)
        if name is None:  # fn( : a function-pointer type
            continue
        if in_test(m.start()):
            continue
        start = body_start(code, name.end())
        if start is None:
            continue
        end = matching(code, start)
        found.append((name.group(), line_of[m.start()], line_of[end] - line_of[m.start()] + 1))
    return found


def is_test_path(path):
    return path.name in TEST_FILES or any(part in TEST_DIRS for part in path.parts[:-1])


def rust_files(paths):
    for p in map(Path, paths):
        if p.is_dir():
            yield from sorted(q for q in p.rglob("*.rs") if not is_test_path(q.relative_to(p)))
        elif p.suffix == ".rs" and not is_test_path(p):
            yield p


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=120, help="longest length allowed (lines)")
    parser.add_argument("paths", nargs="*", default=DEFAULT_ROOTS)
    args = parser.parse_args()
    rows = []
    for f in rust_files(args.paths):
        for name, line, length in functions(f.read_text(encoding="utf-8")):
            if length > args.max:
                rows.append((length, f"{f}:{line}", name))
    rows.sort(key=lambda r: (-r[0], r[1]))
    for length, where, name in rows:
        print(f"{where}  {length} lines  {name}")
    print(f"{len(rows)} functions longer than {args.max} lines")


if __name__ == "__main__":
    sys.exit(main())
