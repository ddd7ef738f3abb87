#!/usr/bin/env python3
"""The layout rules the build cannot see: no file in framework/sampling over 400 lines, no function
over 100 lines in framework/sampling or services, and no request effort indexed as parallel
[G * 2] arrays ("[2 * g") outside framework/motion/effort_ask.*. Prints the five largest
functions of those areas either way."""
import pathlib
import re
import sys

ROOT = pathlib.Path(sys.argv[1])
MAX_FILE, MAX_FUNCTION = 400, 100
SIZED = ["framework/sampling", "services"]
# A definition starts at column 0 (the project's format puts every function there) and ends at
# the first line that is a lone closing brace at column 0.
NOT_A_FUNCTION = re.compile(r"^(namespace|struct|class|enum|union|extern|template\s*<[^>]*>\s*(struct|class))\b")


def functions(path):
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line and not line[0].isspace() and not line.startswith(("#", "//", "}")) and not NOT_A_FUNCTION.match(line):
            # The signature may span lines; the body opens on the line that ends with "{".
            j = i
            while j < len(lines) and not lines[j].rstrip().endswith(("{", ";", "}")):
                j += 1
            if j < len(lines) and lines[j].rstrip().endswith("{") and "(" in "".join(lines[i:j + 1]):
                k = j + 1
                while k < len(lines) and lines[k] != "}" and not lines[k].startswith("};"):
                    k += 1
                name = re.sub(r"\s+", " ", " ".join(lines[i:j + 1]).split("(")[0]).split(" ")[-1]
                yield name, i + 1, k - i + 1
                i = k
        i += 1


problems, sizes = [], []
for area in SIZED:
    for path in sorted((ROOT / area).glob("*.cpp")) + sorted((ROOT / area).glob("*.h")):
        rel = path.relative_to(ROOT)
        n = len(path.read_text().splitlines())
        if area == "framework/sampling" and n > MAX_FILE:
            problems.append(f"{rel}: {n} lines (at most {MAX_FILE} in {area})")
        for name, line, length in functions(path):
            sizes.append((length, f"{rel}:{line} {name}"))
            if length > MAX_FUNCTION:
                problems.append(f"{rel}:{line}: {name} is {length} lines (at most {MAX_FUNCTION} in {area})")
for area in ["framework", "services", "tools", "plugins", "bench"]:
    for path in sorted((ROOT / area).rglob("*")):
        if path.suffix not in (".cpp", ".h") or path.name.startswith("effort_ask."):
            continue
        for no, line in enumerate(path.read_text().splitlines(), 1):
            if "[2 * g" in line or "[2 * k" in line:
                problems.append(f"{path.relative_to(ROOT)}:{no}: an effort indexed as [G * 2] arrays: {line.strip()}")
print("largest functions in " + ", ".join(SIZED) + ":")
for length, where in sorted(sizes, reverse=True)[:5]:
    print(f"  {length:4d} lines  {where}")
for p in problems:
    print("FAIL " + p)
sys.exit(1 if problems else 0)
