#!/usr/bin/env python3
"""Rate-distortion table of the corpus for BENCHMARKS.md.

    python3 scripts/rd-table.py [--bin target/release/dymesh] [--kg 0.1 0.3 1.0] [--extra ARGS]

Encodes chicken and horse-gallop at each KG target, measures with
`dymesh eval` (KG, STED) and `dymesh info` (chunk sizes), and prints a
Markdown table. Every figure comes from the commands it prints.
"""
import argparse, json, os, shlex, subprocess, sys, tempfile, time

here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
data = os.path.join(here, "..", "shared", "data")


def run(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(here, "target", "release", "dymesh"))
    ap.add_argument("--kg", nargs="+", type=float, default=[0.1, 0.3, 1.0])
    ap.add_argument("--names", nargs="+", default=["chicken", "horse-gallop"])
    ap.add_argument("--extra", default="--clusters 1", help="extra encode arguments")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    print("| sequence | command | bytes | bpfv | KG % | STED | basis | CONN | VMAP | CLUS | BASI | MEAN | COEF | encode s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in a.names:
        obj, pc2 = os.path.join(data, name + ".obj"), os.path.join(data, name + ".pc2")
        for kg in a.kg:
            out = os.path.join(tmp, f"{name}-{kg}.dym")
            extra = shlex.split(a.extra)
            t = time.time()
            e = run([a.bin, "encode", obj, pc2, "-o", out, "--kg", str(kg), *extra, "--json"])
            secs = time.time() - t
            i = run([a.bin, "info", out, "--json"])
            v = run([a.bin, "eval", obj, pc2, out, "--json"])
            c = i["chunk_bytes"]
            shown = f"`dymesh encode {name}.obj {name}.pc2 -o out.dym --kg {kg} {a.extra}".rstrip() + "`"
            print(f"| {name} | {shown} | {v['bytes']} | {v['bpfv']:.4f} | {v['kg_percent']:.4f} | {v['sted']:.5f} | "
                  f"{','.join(map(str, i['basis_sizes']))} | {c['connectivity']} | {c['vertex_map']} | "
                  f"{c['cluster_table']} | {c['basis']} | {c['means']} | {c['coefficients']} | {secs:.2f} |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
