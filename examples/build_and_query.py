"""Builds a map from a scan (or a synthetic building) and asks it instructions, as a robot would.

    PYTHONPATH=build/python /usr/bin/python3 examples/build_and_query.py [SCAN] ["instruction" ...]

Without a scan it uses openplace.synth(seed=7); the map is kept in memory (Map.save writes it).
"""
import sys

import openplace


def main():
    args = sys.argv[1:]
    if args and not args[0].startswith("-") and "." in args[0]:
        source = args.pop(0)
    else:
        source, _ = openplace.synth(seed=7, points=1_500_000)
    instructions = args or ["I'm feeling hungry", "I need to use the toilet", "time to sleep"]
    m = openplace.Map.build(source)
    print(m)
    for instruction in instructions:
        answer = m.query(instruction)
        rooms = ", ".join("%d (%s)" % (r["id"], r["type"] or "?") for r in answer["rooms"])
        print("%r: %s" % (instruction, rooms))
        print("   ", answer["guarantee"])


if __name__ == "__main__":
    main()
