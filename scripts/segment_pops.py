"""Border pops of a segmented file: per-frame KG error (100 ||B_f - B~_f|| / ||B_f - E(B_f)||)
of the frames at the borders between segments (not the file's first and last) vs their
segment's mean, and the frame-to-frame jump
|e(f+1) - e(f)| of that per-frame error across borders vs inside segments.
usage: scripts/segment_pops.py ORIGINAL.pc2 DECODED.pc2 SEGMENT_FRAMES(comma list)"""
import sys, struct, numpy as np
def pc2(p):
    b = open(p, 'rb').read()
    _, _, n, _, _, f = struct.unpack('<12siiffi', b[:32])
    return np.frombuffer(b[32:], dtype='<f4').reshape(f, n, 3).astype(np.float64)
a, d = pc2(sys.argv[1]), pc2(sys.argv[2])
lens = [int(x) for x in sys.argv[3].split(',')]
err = ((a - d) ** 2).sum(axis=(1, 2))
den = ((a - a.mean(axis=1, keepdims=True)) ** 2).sum(axis=(1, 2))
kg = 100 * np.sqrt(err / den)
print("file KG %.4f %%" % (100 * np.sqrt(err.sum() / den.sum())))
starts = np.cumsum([0] + lens[:-1])
ratios = []
for s, n in zip(starts, lens):
    seg = kg[s:s + n]
    m = seg.mean()
    print("segment frames %d..%d: mean per-frame KG %.4f, first %.4f (%.2fx), last %.4f (%.2fx), max %.4f" %
          (s, s + n, m, seg[0], seg[0] / m, seg[-1], seg[-1] / m, seg.max()))
    if s > 0:
        ratios.append(seg[0] / m)
    if s + n < len(kg):
        ratios.append(seg[-1] / m)
jump = np.abs(np.diff(kg))
border = np.array([s - 1 for s in starts[1:]])
inside = np.setdiff1d(np.arange(len(jump)), border)
print("inner border frames / their segment mean: max %.2fx, mean %.2fx" % (max(ratios), np.mean(ratios)))
print("per-frame KG jump across borders: %s; inside: mean %.4f, p95 %.4f, max %.4f" %
      (", ".join("%.4f" % jump[b] for b in border), jump[inside].mean(), np.percentile(jump[inside], 95), jump[inside].max()))
# The error itself also jumps when the reconstruction does: ||B~_(f+1) - B~_f|| vs ||B_(f+1) - B_f||.
dd = np.sqrt(((d[1:] - d[:-1]) ** 2).sum(axis=(1, 2)))
da = np.sqrt(((a[1:] - a[:-1]) ** 2).sum(axis=(1, 2)))
extra = np.sqrt((((d[1:] - d[:-1]) - (a[1:] - a[:-1])) ** 2).sum(axis=(1, 2))) / np.sqrt(den[1:])* 100
print("motion error |(B~_(f+1)-B~_f) - (B_(f+1)-B_f)| (KG units) across borders: %s; inside: mean %.4f, p95 %.4f, max %.4f" %
      (", ".join("%.4f" % extra[b] for b in border), extra[inside].mean(), np.percentile(extra[inside], 95), extra[inside].max()))
# The endpoint effect: per-frame KG / segment mean by distance from the segment's start and end, averaged over segments.
# (inner borders only: a segment's start after another, its end before another).
prof_s = [np.mean([kg[s + i] / kg[s:s + n].mean() for s, n in zip(starts[1:], lens[1:])]) for i in range(5)]
prof_e = [np.mean([kg[s + n - 1 - i] / kg[s:s + n].mean() for s, n in zip(starts[:-1], lens[:-1])]) for i in range(5)]
print("profile from start: " + " ".join("%.2f" % x for x in prof_s) + "; from end: " + " ".join("%.2f" % x for x in prof_e))
