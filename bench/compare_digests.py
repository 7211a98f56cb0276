#!/usr/bin/env python3
"""Compares two grounding_digest dumps (bench/grounding_digest.cpp): exit 0 when they are identical.

Otherwise prints, per scene that differs: object counts, whether the label image changed, and
for scenes with the same objects the largest centre / extent change (metres) and the objects
whose pixels changed; then a summary line. Usage: compare_digests.py before.txt after.txt
"""
import sys


def parse(path):
    scenes = {}
    order = []
    key = None
    for line in open(path):
        if not line.startswith(" "):
            f = line.split()
            key = (f[0], f[1], f[2])
            scenes[key] = {"head": line.rstrip(), "objects": f[f.index("objects") + 1],
                           "labels": f[f.index("labels") + 1], "planes": [], "obj": []}
            order.append(key)
        elif line.startswith("  plane"):
            scenes[key]["planes"].append(line.rstrip())
        else:
            f = line.split()
            vals = {}
            name = None
            for tok in f[1:]:
                try:
                    vals[name].append(float(tok))
                except (ValueError, KeyError, TypeError):
                    name = tok
                    vals.setdefault(name, [])
            scenes[key]["obj"].append((f[0], line.rstrip(), vals))
    return scenes, order


def main():
    a, order = parse(sys.argv[1])
    b, _ = parse(sys.argv[2])
    differ = 0
    worst_centre = 0.0
    for key in order:
        if key not in b:
            print(" ".join(key), "missing in", sys.argv[2])
            differ += 1
            continue
        sa, sb = a[key], b[key]
        if sa["head"] == sb["head"] and sa["planes"] == sb["planes"] and \
                [o[1] for o in sa["obj"]] == [o[1] for o in sb["obj"]]:
            continue
        differ += 1
        print(" ".join(key) + ":", f"objects {sa['objects']} -> {sb['objects']},",
              "label image " + ("same" if sa["labels"] == sb["labels"] else "changed"),
              ", planes " + ("same" if sa["planes"] == sb["planes"] else "changed"))
        if len(sa["obj"]) != len(sb["obj"]):
            continue
        for (la, ta, va), (lb, tb, vb) in zip(sa["obj"], sb["obj"]):
            if ta == tb:
                continue
            dc = max(abs(x - y) for x, y in zip(va["centre"], vb["centre"]))
            de = max(abs(x - y) for x, y in zip(va["extents"], vb["extents"]))
            worst_centre = max(worst_centre, dc)
            print(f"    {la}: pixels {va['pixels'][0]:.0f} -> {vb['pixels'][0]:.0f},"
                  f" centre moved {1e3 * dc:.4f} mm, extents {1e3 * de:.4f} mm")
    print(f"{len(order)} scenes compared, {differ} differ; largest centre change"
          f" {1e3 * worst_centre:.4f} mm (scenes with the same object count)")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
