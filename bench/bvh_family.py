#!/usr/bin/env python3
"""The BVH family measured with the harness, single-threaded, and summarised:

  perf      bvh (binned SAH), bvh:split=sah, bvh:split=embree and embree on diffuse rays of
            teapot-stadium, the bunny and spd-balls (each when present): throughput x Embree,
            build time x Embree, node visits per ray and ns per node visit
  orderings every builder, bvh:order=unordered|any and bvh:bounds=sphere: node visits per ray
            (deterministic counters) on clustered scenes (teapot-stadium, clusters, the bunny),
            on long thin triangles (generated meshes: axis-aligned planks, slivers in random
            directions; the slivers stress scene) and on Sponza (random rays: the default camera
            sees only its roof)
  volumes   bv:kind=... on the clustered scenes and a field of teapots (instances), shadow rays: the Weghorst-Hooper-
            Greenberg trade-off, tightness (volume hits that miss the object) next to test cost

    python3 bench/bvh_family.py build/release/harness/raybench [--out results/bvh-family] [--reps 9]
"""
import argparse
import csv
import os
import random
import statistics
import subprocess
import sys

SHARED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "data")
SPLITS = ["midpoint", "median", "sah", "binned-sah", "hierarchy", "lbvh", "sbvh", "incremental", "embree"]


def write_slivers(path, aligned, n=60000, seed=1):
    """Long thin triangles through a unit cube, along the axes (planks, as in architecture) or in
    random directions: spatial splits' case."""
    rng = random.Random(seed)
    with open(path, "w") as f:
        for i in range(n):
            a = [rng.random() for _ in range(3)]
            if aligned:
                axis, side = rng.sample(range(3), 2)
                d = [0.0, 0.0, 0.0]
                d[axis] = 0.5
                w = [0.0, 0.0, 0.0]
                w[side] = 0.002 * rng.random()
            else:
                d = [0.5 * (rng.random() - 0.5) for _ in range(3)]
                w = [0.002 * rng.random() for _ in range(3)]
            b = [a[k] + d[k] for k in range(3)]
            for p in (a, b, [b[k] + w[k] for k in range(3)]):
                f.write("v %.6f %.6f %.6f\n" % tuple(p))
        for i in range(n):
            f.write("f %d %d %d\n" % (3 * i + 1, 3 * i + 2, 3 * i + 3))


def run(raybench, out, scenes, accels, workloads, reps, extra=()):
    cmd = [raybench, "run", "--threads", "1", "--reps", str(reps), "--out", out]
    for flag, values in (("--scene", scenes), ("--accel", accels), ("--workload", workloads)):
        for v in values:
            cmd += [flag, v]
    cmd += list(extra)
    print("$ " + " ".join(cmd), file=sys.stderr)
    # Exit 1 is expected: bvh:order=any mismatches brute force on purpose.
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "results.csv")) as f:
        return list(csv.DictReader(f))


def jobs(rows):
    """One summary per scene x accel x workload: medians of the timed repetitions."""
    by = {}
    for r in rows:
        by.setdefault((r["scene"], r["accel"], r["params"], r["workload"]), []).append(r)
    out = []
    for (scene, accel, params, workload), rs in by.items():
        r = rs[0]
        n = max(1, int(r["rays"]))
        count = lambda key: int(r[key]) / n if r[key] else float("nan")
        ms = statistics.median(float(x["trace_ms"]) for x in rs) if r["status"] in ("ok", "mismatch") else float("nan")
        out.append({"scene": os.path.basename(scene), "accel": accel, "params": params, "workload": workload,
                    "status": r["status"], "mrays": n / (ms * 1e3) if ms == ms and ms > 0 else float("nan"),
                    "build_ms": float(r["build_ms"]), "nodes": count("node_visits"), "leaves": count("leaf_visits"),
                    "prims": count("prim_tests"),
                    "miss": int(r["leaf_misses"]) / max(1, int(r["leaf_visits"])) if r.get("leaf_misses") else float("nan"),
                    "ns_per_node": ms * 1e6 / int(r["node_visits"]) if r["node_visits"] and ms == ms and int(r["node_visits"]) else float("nan"),
                    "sah": r["sah_cost"], "mismatches": r["mismatches"], "structure": dict(
                        kv.split("=") for kv in r["structure"].split(";") if "=" in kv)})
    return out


DEFAULTS = {"split": "binned-sah", "bounds": "aabb", "order": "near-first", "kind": "aabb", "sphere": "welzl", "slabs": "7"}


def short(job):
    """The accelerator spec with only the parameters above that differ from their defaults."""
    keep = [kv for kv in job["params"].split(",") if kv.split("=")[0] in DEFAULTS and kv.split("=", 1)[1] != DEFAULTS[kv.split("=")[0]]]
    return job["accel"] + (":" + ",".join(keep) if keep else "")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("raybench")
    parser.add_argument("--out", default="results/bvh-family")
    parser.add_argument("--reps", type=int, default=9)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)

    listed = subprocess.run([args.raybench, "list"], check=True, capture_output=True, text=True).stdout
    bunny = os.path.join(SHARED, "bun_zipper.ply")
    sponza = os.path.join(SHARED, "sponza.obj")
    clustered = ["teapot-stadium", "clusters"] + ([bunny] if os.path.exists(bunny) else [])
    perf_scenes = clustered + (["spd-balls"] if "spd-balls" in listed else [])
    planks, slivers = os.path.join(args.out, "planks.obj"), os.path.join(args.out, "slivers.obj")
    write_slivers(planks, True)
    write_slivers(slivers, False)

    perf = jobs(run(args.raybench, os.path.join(args.out, "perf"), perf_scenes,
                    ["bvh", "bvh:split=sah", "bvh:split=embree", "embree"], ["diffuse"], args.reps))
    print("\n## Throughput and build time, diffuse rays, 1 thread (medians of %d interleaved repetitions)\n" % args.reps)
    print("| scene | accel | Mrays/s | x embree | build ms | x embree | nodes/ray | prims/ray | ns/node visit | SAH |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for j in perf:
        e = next(x for x in perf if x["scene"] == j["scene"] and x["accel"] == "embree")
        print("| %s | %s | %.3f | %.2f | %.1f | %.2f | %.2f | %.2f | %.2f | %s |" % (
            j["scene"], short(j), j["mrays"], j["mrays"] / e["mrays"], j["build_ms"], j["build_ms"] / e["build_ms"],
            j["nodes"], j["prims"], j["ns_per_node"], j["sah"]))

    variants = ["bvh:split=" + s for s in SPLITS] + ["bvh:order=unordered", "bvh:order=any", "bvh:bounds=sphere"]
    order = jobs(run(args.raybench, os.path.join(args.out, "orderings"), clustered, variants, ["diffuse"], 1))
    thin = [planks, slivers, "slivers:n=60000"] + ([sponza] if os.path.exists(sponza) else [])
    order += jobs(run(args.raybench, os.path.join(args.out, "orderings-random"), thin, variants, ["random:n=20000"], 1))
    print("\n## Node visits per ray (counted pass; diffuse rays, random rays for planks, slivers and Sponza)\n")
    print("| scene | accel | nodes/ray | leaves/ray | prims/ray | SAH | refs/prim | build ms | mismatches |")
    print("|---|---|---|---|---|---|---|---|---|")
    for j in order:
        print("| %s | %s | %.2f | %.2f | %.2f | %s | %s | %.1f | %s |" % (
            j["scene"], short(j), j["nodes"], j["leaves"], j["prims"], j["sah"], j["structure"].get("refs_per_prim", ""),
            j["build_ms"], j["mismatches"]))
    print("\nOrderings the literature reports, in these counts:")
    for scene in sorted({j["scene"] for j in order}):
        v = {short(j): j["nodes"] for j in order if j["scene"] == scene}
        sah, med, mid = v["bvh:split=sah"], v["bvh:split=median"], v["bvh:split=midpoint"]
        near, unordered = v["bvh"], v["bvh:order=unordered"]
        print("- %s: sah %.2f <= median %.2f <= midpoint %.2f: %s; sbvh %.2f < sah: %s; near-first %.2f < unordered %.2f: %s"
              % (scene, sah, med, mid, "yes" if sah <= med <= mid else "no", v["bvh:split=sbvh"],
                 "yes" if v["bvh:split=sbvh"] < sah else "no", near, unordered, "yes" if near < unordered else "no"))

    kinds = ["bv:kind=aabb", "bv:kind=sphere", "bv:kind=sphere,sphere=ritter", "bv:kind=kdop", "bv:kind=kdop,slabs=13",
             "bv:kind=obb", "bv:kind=hull"]
    volumes = jobs(run(args.raybench, os.path.join(args.out, "volumes"), clustered + ["instances"], kinds, ["shadow"], 1,
                       ["--max-pass-seconds", "2"]))
    print("\n## Per-object bounding volumes, shadow rays: tightness next to test cost\n")
    print("| scene | accel | objects | volume tests/ray (b) | volume hits/ray (i) | hits missing the object | "
          "ns per volume test (B) | planes | prims/ray | Mrays/s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for j in volumes:
        s = j["structure"]
        print("| %s | %s | %s | %.2f | %.3f | %.3f | %s | %s | %.0f | %.4f |" % (
            j["scene"], short(j), s.get("objects"), j["nodes"], j["leaves"], j["miss"], s.get("volume_test_ns"),
            s.get("planes_per_volume"), j["prims"], j["mrays"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
