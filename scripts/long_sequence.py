#!/usr/bin/env python3
"""Generates a long animation that does not repeat, from a short one, for the
segments-against-one-PCA table in BENCHMARKS.md:

    python3 scripts/long_sequence.py MESH.obj CLIP.pc2 OUT.pc2 [--frames 2000] [--seed 1]

The clip is played at a playback speed that wanders (a smooth random walk
between 0.3x and 1.7x, bouncing at the clip's ends), and on top of it a
succession of secondary motions comes and goes: each is a smooth local
deformation (a travelling wave over the rest shape, inside a Gaussian region
around a random vertex), active over a random window of 100 to 400 frames
with its own frequency. So the poses keep changing the way a long
performance does: a PCA over all frames needs more components the longer
it is, while any 500 frames use only a few of the motions. Deterministic for
a seed. Writes a standard PC2 (float32), streaming frame by frame.
"""
import argparse, struct
import numpy as np


def read_pc2(path):
    b = open(path, "rb").read()
    _, _, n, start, rate, f = struct.unpack("<12siiffi", b[:32])
    return np.frombuffer(b[32:32 + 12 * n * f], dtype="<f4").reshape(f, n, 3).astype(np.float64), start, rate


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh")
    ap.add_argument("clip")
    ap.add_argument("out")
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    clip, start, rate = read_pc2(a.clip)
    nf, nv = clip.shape[0], clip.shape[1]
    rng = np.random.default_rng(a.seed)
    rest = clip[0]
    extent = (rest.max(axis=0) - rest.min(axis=0)).max()

    # Playback position: speed a smooth random walk, bouncing at the ends.
    speed = np.clip(1.0 + np.cumsum(rng.normal(0, 0.03, a.frames)), 0.3, 1.7)
    pos, direction, times = 0.0, 1.0, []
    for s in speed:
        times.append(pos)
        pos += direction * s
        if pos > nf - 1:
            pos, direction = 2 * (nf - 1) - pos, -1.0
        elif pos < 0:
            pos, direction = -pos, 1.0

    # Secondary motions: one starts every 60 frames on average.
    motions = []
    t = 0
    while t < a.frames:
        length = int(rng.integers(100, 400))
        centre = rest[rng.integers(nv)]
        radius = extent * rng.uniform(0.15, 0.4)
        weight = np.exp(-((rest - centre) ** 2).sum(axis=1) / (2 * radius ** 2))
        k = rng.normal(size=3)
        k *= rng.uniform(1.0, 4.0) * 2 * np.pi / extent / np.linalg.norm(k)
        phase = rest @ k
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        motions.append(dict(start=t, length=length, weight=weight, phase=phase, dir=d,
                            amp=extent * rng.uniform(0.01, 0.04),
                            omega=2 * np.pi / rng.uniform(20, 80)))
        t += int(rng.integers(30, 90))

    with open(a.out, "wb") as out:
        out.write(struct.pack("<12siiffi", b"POINTCACHE2\0", 1, nv, start, rate, a.frames))
        for f, p in enumerate(times):
            i = min(int(p), nf - 2)
            x = p - i
            frame = (1 - x) * clip[i] + x * clip[i + 1]
            for m in motions:
                u = (f - m["start"]) / m["length"]
                if 0 < u < 1:
                    envelope = np.sin(np.pi * u) ** 2
                    wave = np.sin(m["phase"] - m["omega"] * f)
                    frame = frame + (m["amp"] * envelope * m["weight"] * wave)[:, None] * m["dir"]
            out.write(frame.astype("<f4").tobytes())


if __name__ == "__main__":
    main()
