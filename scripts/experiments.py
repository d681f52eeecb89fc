#!/usr/bin/env python3
"""Regenerates docs/clustering-experiments.md and its SVG plots: the thesis' clustering
studies (figs. 22-32) on chicken and horse-gallop, with dymesh.

    python3 scripts/experiments.py [--bin target/release/dymesh] [--quick]

Every number comes from running `dymesh encode ... --json`, `dymesh info
--json` and `dymesh eval --json`; the command lines are in the page.
Takes about 20-40 minutes on a 2-core machine (`--quick`: a few minutes,
fewer points).
"""
import argparse, json, os, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(HERE, "..", "shared", "data")
DOCS = os.path.join(HERE, "docs")
IMG = os.path.join(DOCS, "img")
METHODS = ["kmeans-l1", "kmeans-l2", "facility", "edge-collapse", "edge-collapse-zero", "random"]
SEQS = ["chicken", "horse-gallop"]


class Runner:
    def __init__(self, binary):
        self.bin = binary
        self.tmp = tempfile.mkdtemp()
        self.count = 0

    def encode(self, seq, args):
        obj, pc2 = os.path.join(DATA, seq + ".obj"), os.path.join(DATA, seq + ".pc2")
        self.count += 1
        out = os.path.join(self.tmp, f"{self.count}.dym")
        cmd = [self.bin, "encode", obj, pc2, "-o", out, *args, "--json"]
        t = time.time()
        e = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
        secs = time.time() - t
        info = json.loads(subprocess.run([self.bin, "info", out, "--json"], check=True, capture_output=True, text=True).stdout)
        ev = json.loads(subprocess.run([self.bin, "eval", obj, pc2, out, "--json"], check=True, capture_output=True, text=True).stdout)
        c = info["chunk_bytes"]
        r = dict(seq=seq, args=" ".join(args), bytes=ev["bytes"], bpfv=ev["bpfv"], kg=ev["kg_percent"], sted=ev["sted"],
                 clusters=info["clusters"], basis=info["basis_sizes"], seconds=secs,
                 pca=c["basis"] + c["means"] + c["coefficients"], basis_bytes=c["basis"], coef_bytes=c["coefficients"],
                 mean_bytes=c["means"])
        os.remove(out)
        print(f"  {seq} {r['args']}: {r['bytes']} B, KG {r['kg']:.4f}, STED {r['sted']:.5f}, K {r['clusters']}, {secs:.1f} s",
              file=sys.stderr)
        return r


def svg_plot(path, title, xlabel, ylabel, series, logx=False):
    """A small dependency-free line plot: series = [(name, [(x, y), ...]), ...]."""
    import math
    W, H, L, R, T, B = 640, 400, 70, 160, 40, 50
    pts = [p for _, s in series for p in s]
    if not pts:
        return
    fx = (lambda x: math.log10(x)) if logx else (lambda x: x)
    xs = [fx(p[0]) for p in pts]; ys = [p[1] for p in pts]
    x0, x1 = min(xs), max(xs); y0, y1 = min(0.0, min(ys)), max(ys)
    if x1 == x0: x1 = x0 + 1
    if y1 == y0: y1 = y0 + 1
    y1 *= 1.05
    sx = lambda x: L + (fx(x) - x0) / (x1 - x0) * (W - L - R)
    sy = lambda y: H - B - (y - y0) / (y1 - y0) * (H - T - B)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{W/2}" y="20" text-anchor="middle" font-size="14">{title}</text>',
           f'<line x1="{L}" y1="{H-B}" x2="{W-R}" y2="{H-B}" stroke="black"/>',
           f'<line x1="{L}" y1="{T}" x2="{L}" y2="{H-B}" stroke="black"/>',
           f'<text x="{(L+W-R)/2}" y="{H-12}" text-anchor="middle">{xlabel}</text>',
           f'<text x="16" y="{(T+H-B)/2}" text-anchor="middle" transform="rotate(-90 16 {(T+H-B)/2})">{ylabel}</text>']
    for i in range(6):
        yv = y0 + (y1 - y0) * i / 5
        out.append(f'<text x="{L-6}" y="{sy(yv)+4}" text-anchor="end">{yv:.4g}</text>')
        out.append(f'<line x1="{L}" y1="{sy(yv)}" x2="{W-R}" y2="{sy(yv)}" stroke="#ddd"/>')
    xt = sorted(set(p[0] for p in pts))
    step = max(1, len(xt) // 8)
    for xv in xt[::step]:
        out.append(f'<text x="{sx(xv)}" y="{H-B+16}" text-anchor="middle">{xv:.3g}</text>')
    for i, (name, s) in enumerate(series):
        col = colors[i % len(colors)]
        s = sorted(s)
        d = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in s)
        out.append(f'<polyline fill="none" stroke="{col}" stroke-width="2" points="{d}"/>')
        for x, y in s:
            out.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="3" fill="{col}"/>')
        out.append(f'<line x1="{W-R+10}" y1="{T+18*i}" x2="{W-R+30}" y2="{T+18*i}" stroke="{col}" stroke-width="2"/>')
        out.append(f'<text x="{W-R+35}" y="{T+18*i+4}">{name}</text>')
    out.append("</svg>")
    open(path, "w").write("\n".join(out))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(HERE, "target", "release", "dymesh"))
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    run = Runner(a.bin)
    os.makedirs(IMG, exist_ok=True)
    md = ["# Clustering experiments", "",
          "Regenerated by `python3 scripts/experiments.py` (which drives `dymesh encode --json`, "
          "`dymesh info --json` and `dymesh eval --json`). Machine: see BENCHMARKS.md. "
          "Sizes are whole `.dym` files; *PCA stream* = basis + means + coefficients chunks. "
          "KG error and STED (d = 1, w = 1, dt = 0.3, c = 0.5) are measured on the decoded files. Encode times are the wall time of each `dymesh encode` run as the machine was during the run (the committed page was made while fuzzers shared the 2 cores, so its times are up to 3x those of a quiet machine; BENCHMARKS.md has quiet-machine timings).", ""]
    ks = [1, 2, 3, 4, 6, 8, 10, 12, 16, 20] if not a.quick else [1, 2, 4, 8, 12]

    # Figs. 22-23 and 26-27: size vs cluster count, per method.
    md += ["## Size vs cluster count (thesis figs. 22-23, 26, 27)", "",
           "At `--kg 0.1`, for k-means with L1 (the default method), with L2 and random clustering, each as the "
           "method leaves it (`--refine 0`), and k-means L1 followed by dymesh's k-subspace refinement (the default, "
           "`--refine 4`). K on the x axis is the count after repair.", ""]
    for seq in SEQS:
        table = ["| method | " + " | ".join(f"K={k}" for k in ks) + " |", "|---|" + "---:|" * len(ks)]
        series_total, series_pca = [], []
        for m in ["kmeans-l1", "kmeans-l2", "random", "kmeans-l1+refine"]:
            method, refine = (m, "0") if "+" not in m else (m.split("+")[0], "4")
            rs = [run.encode(seq, ["--kg", "0.1", "--clusters", str(k), "--clustering", method, "--refine", refine]) for k in ks]
            table.append(f"| {m} bytes (PCA stream) | " + " | ".join(f"{r['bytes']} ({r['pca']})" for r in rs) + " |")
            series_total.append((m, [(r["clusters"], r["bytes"] / 1000) for r in rs]))
            series_pca.append((m + " PCA", [(r["clusters"], r["pca"] / 1000) for r in rs]))
        svg_plot(os.path.join(IMG, f"{seq}-size-vs-clusters.svg"), f"{seq}: size vs clusters (KG 0.1 %)",
                 "clusters (after repair)", "kB", series_total + series_pca)
        md += [f"### {seq}", "", f"![size vs clusters](img/{seq}-size-vs-clusters.svg)", "",
               f"Command: `dymesh encode {seq}.obj {seq}.pc2 -o out.dym --kg 0.1 --clusters K --clustering METHOD --refine R`", ""]
        md += table + [""]
        auto = run.encode(seq, ["--kg", "0.1"])
        md += [f"`--clusters auto` (default) chooses K = {auto['clusters']}: {auto['bytes']} bytes, "
               f"KG {auto['kg']:.4f} %, STED {auto['sted']:.5f}, {auto['seconds']:.1f} s.", ""]

    # Fig. 25: basis vectors per cluster at KG 0.8 / 0.4 / 0.1.
    md += ["## Basis vectors per cluster (thesis fig. 25)", "",
           "`--clusters 1` against `--clusters 8 --refine 0` (k-means L1):", "",
           "| sequence | KG target | K=1 basis | K=8 basis per cluster | K=8 mean |", "|---|---:|---:|---|---:|"]
    for seq in SEQS:
        for kg in ["0.8", "0.4", "0.1"]:
            one = run.encode(seq, ["--kg", kg, "--clusters", "1"])
            eight = run.encode(seq, ["--kg", kg, "--clusters", "8", "--refine", "0"])
            mean = sum(eight["basis"]) / len(eight["basis"])
            md.append(f"| {seq} | {kg} | {one['basis'][0]} | {', '.join(map(str, eight['basis']))} | {mean:.1f} |")
    md += [""]

    # Figs. 28-32: every method on RD curves.
    kgs = ["0.05", "0.1", "0.2", "0.4", "0.8"] if not a.quick else ["0.1", "0.4"]
    md += ["## Every method on rate-distortion curves (thesis figs. 28-32)", "",
           "Each method at K = 8 (before repair) as the method leaves it (`--refine 0`), `--kg` targets "
           + ", ".join(kgs) + "; one cluster for reference. Encode time is the whole `dymesh encode` run.", ""]
    for seq in SEQS:
        rows, kg_series, sted_series = [], [], []
        for m in ["single"] + METHODS:
            pts = []
            for kg in kgs:
                args = ["--kg", kg, "--clusters", "1"] if m == "single" else ["--kg", kg, "--clusters", "8", "--clustering", m, "--refine", "0"]
                r = run.encode(seq, args)
                pts.append(r)
                rows.append(f"| {m} | {kg} | {r['bytes']} | {r['bpfv']:.4f} | {r['kg']:.4f} | {r['sted']:.5f} | {r['clusters']} | {r['seconds']:.1f} |")
            kg_series.append((m, [(r["bpfv"], r["kg"]) for r in pts]))
            sted_series.append((m, [(r["bpfv"], r["sted"]) for r in pts]))
        svg_plot(os.path.join(IMG, f"{seq}-rd-kg.svg"), f"{seq}: KG error vs rate", "bpfv", "KG error (%)", kg_series)
        svg_plot(os.path.join(IMG, f"{seq}-rd-sted.svg"), f"{seq}: STED vs rate", "bpfv", "STED", sted_series)
        md += [f"### {seq}", "", f"![RD KG](img/{seq}-rd-kg.svg) ![RD STED](img/{seq}-rd-sted.svg)", "",
               "| method | --kg | bytes | bpfv | KG % | STED | K | encode s |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
        md += rows + [""]
    # Borders: STED of the default clustered result against one cluster at the same bytes.
    md += ["## Cluster borders: STED at equal size", "",
           "Clustering can open cracks along cluster borders that KG hardly sees (thesis 4.2). For each "
           "sequence, the default encoding at `--kg 0.1` is compared with a single-cluster encoding whose "
           "`--kg` target was searched (bisection) to give the same size or smaller:", "",
           "| sequence | clustered bytes | KG % | STED | one cluster: --kg | bytes | KG % | STED |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for seq in SEQS:
        c = run.encode(seq, ["--kg", "0.1"])
        lo, hi, single = 0.1, 5.0, None
        for _ in range(8):
            mid = (lo * hi) ** 0.5
            r = run.encode(seq, ["--kg", f"{mid:.5f}", "--clusters", "1"])
            if r["bytes"] <= c["bytes"]:
                single, hi = (mid, r), mid
            else:
                lo = mid
        if single:
            kg, r = single
            md.append(f"| {seq} | {c['bytes']} | {c['kg']:.4f} | {c['sted']:.5f} | {kg:.4f} | {r['bytes']} | "
                      f"{r['kg']:.4f} | {r['sted']:.5f} |")
    md += [""]
    open(os.path.join(DOCS, "clustering-experiments.md"), "w").write("\n".join(md) + "\n")
    print(f"wrote docs/clustering-experiments.md ({run.count} encodes)", file=sys.stderr)


if __name__ == "__main__":
    main()
