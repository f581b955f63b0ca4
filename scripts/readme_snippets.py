#!/usr/bin/env python3
"""Writes every ```cpp block of a Markdown file as a compilable translation unit.

Usage: readme_snippets.py README.md OUTDIR
The block's #include lines stay at the top; the rest becomes the body of main(), after
readme_snippet_context.h, which declares the names the snippets use as a user's program would
have them (source, target, putative, fragments). Prints the paths written, one per line (CMake list).
"""
import os
import re
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    text = open(sys.argv[1], encoding="utf-8").read()
    blocks = re.findall(r"^```cpp\n(.*?)^```", text, flags=re.S | re.M)
    os.makedirs(sys.argv[2], exist_ok=True)
    paths = []
    for k, block in enumerate(blocks):
        lines = block.splitlines()
        includes = [l for l in lines if l.startswith("#include")]
        body = [l for l in lines if not l.startswith("#include")]
        unit = "\n".join(includes + ['#include "readme_snippet_context.h"', "", "int main()", "{"] +
                         ["  " + l if l else l for l in body] + ["  return 0;", "}", ""])
        path = os.path.join(sys.argv[2], "readme_snippet_%d.cpp" % k)
        if not os.path.exists(path) or open(path, encoding="utf-8").read() != unit:
            with open(path, "w", encoding="utf-8") as f:
                f.write(unit)
        paths.append(path)
    print(";".join(paths))


if __name__ == "__main__":
    main()
