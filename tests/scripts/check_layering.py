#!/usr/bin/env python3
"""Checks the stage layering of docs/ARCHITECTURE.md against the code:

- the stage order is the order of add_subdirectory() in src/openplace/CMakeLists.txt (lowest first);
- a stage's library sources (not its *_test.cc) include only headers of its own stage and of the stages its
  CMake target names in DEPS, each of them lower in the order;
- a test includes its own stage, lower stages, the stages its test target links (test-only dependencies,
  such as synth for segment's synthetic scenes) and the header-only helpers of src/openplace/testing/.

    python3 tests/scripts/check_layering.py

Prints each violation (file, line, the include and why) and exits 1 when there is one.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(ROOT, "src", "openplace")
INCLUDE = re.compile(r'^\s*#\s*include\s+"openplace/([a-z_]+)/[^"]+"')


def stage_order():
    with open(os.path.join(SRC, "CMakeLists.txt")) as f:
        return re.findall(r"add_subdirectory\((\w+)\)", f.read())


def declared_deps(stage, kind="library"):
    """The stages a stage's library (kind "library") or its tests (kind "test") name in DEPS."""
    path = os.path.join(SRC, stage, "CMakeLists.txt")
    if not os.path.exists(path):
        return set()
    with open(path) as f:
        text = f.read()
    pattern = (r"openplace_add_library\(openplace_%s(?:_lib)?\s(.*?)\)" % stage if kind == "library"
               else r"openplace_add_test\(\w+\s(.*?)\)")
    found = set()
    for m in re.finditer(pattern, text, re.S):
        deps = re.search(r"DEPS(.*)", m.group(1), re.S)
        if deps:
            found |= {d[:-4] if d.endswith("_lib") else d for d in re.findall(r"openplace_(\w+)", deps.group(1))}
    return found


def includes(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if m:
                yield number, m.group(1), line.strip()


def main():
    order = stage_order()
    rank = {s: i for i, s in enumerate(order)}
    problems = []
    for stage in order:
        deps = declared_deps(stage)
        test_deps = declared_deps(stage, "test") | deps
        for dep in sorted(deps):
            if dep in rank and rank[dep] >= rank[stage]:
                problems.append("src/openplace/%s/CMakeLists.txt: links %s, which is not below it" % (stage, dep))
        folder = os.path.join(SRC, stage)
        for name in sorted(os.listdir(folder)):
            if not name.endswith((".h", ".cc")):
                continue
            test = name.endswith("_test.cc") or stage == "testing" or name == "fake_hub.h"
            rel = "src/openplace/%s/%s" % (stage, name)
            for number, used, line in includes(os.path.join(folder, name)):
                if used == stage:
                    continue
                if test and used == "testing":
                    continue  # the test-only helpers (header only)
                if used not in rank:
                    problems.append("%s:%d: %s: no stage %s" % (rel, number, line, used))
                elif test:
                    if rank[used] >= rank[stage] and used not in test_deps:
                        problems.append("%s:%d: %s: a test of %s uses the higher stage %s, which its test target does not link"
                                        % (rel, number, line, stage, used))
                elif rank[used] >= rank[stage]:
                    problems.append("%s:%d: %s: %s may not use the higher stage %s" % (rel, number, line, stage, used))
                elif used not in deps:
                    problems.append("%s:%d: %s: %s uses %s without naming it in its CMake DEPS" % (rel, number, line, stage, used))
    for p in problems:
        print(p)
    print("%d stages, %d layering problems" % (len(order), len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
