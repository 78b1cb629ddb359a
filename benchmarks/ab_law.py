"""The contact law of another commit against this one, on one block of pairs.

    python benchmarks/ab_law.py COMMIT

Both versions of ``kernels._law_block`` run on the same block of BLOCK touching pairs
(random but realistic: grit-46 radii, overlaps up to 1e-3 of the distance, small
velocities and histories), in alternating rounds of 2000 calls. Printed: the largest
relative difference of their results, the best time per pair of each and the median
and range of the per-round speed-ups. The law alone, without the loads and stores
around it, so that a change to it is measured without the noise of the whole engine.
"""

import io, subprocess, tarfile, tempfile, sys, time, importlib
from pathlib import Path
import numpy as np
root = Path(__file__).resolve().parent.parent
tmp = Path(tempfile.mkdtemp())
blob = subprocess.run(["git", "-C", str(root), "archive", sys.argv[1], "src/virtualwheel"], check=True, capture_output=True).stdout
with tarfile.open(fileobj=io.BytesIO(blob)) as tar: tar.extractall(tmp, filter="data")
(tmp / "src" / "virtualwheel").rename(tmp / "vw_old"); sys.path.insert(0, str(tmp))
old = importlib.import_module("vw_old.dem.kernels")
import virtualwheel.dem.kernels as new
import numba
from numba import njit
K = new
rng = np.random.default_rng(0)
B = K.BLOCK
b0 = np.zeros(K.BLOCK_FIELDS * B)
R = 1.7e-4
ri = R * (0.8 + 0.4 * rng.random(B)); rj = R * (0.8 + 0.4 * rng.random(B))
dist = (ri + rj) * (1 - 1e-3 * rng.random(B))
n = rng.normal(size=(B, 3)); n /= np.linalg.norm(n, axis=1)[:, None]
for f, v in ((K.B_DX, n[:, 0] * dist), (K.B_DY, n[:, 1] * dist), (K.B_DZ, n[:, 2] * dist), (K.B_RI, ri), (K.B_RJ, rj),
             (K.B_MI, 4e3 * ri**3 * 4.19), (K.B_MJ, 4e3 * rj**3 * 4.19)):
    b0[f * B:(f + 1) * B] = v
for f in (K.B_VX, K.B_VY, K.B_VZ, K.B_WX, K.B_WY, K.B_WZ):
    b0[f * B:(f + 1) * B] = 1e-3 * rng.normal(size=B)
for f in (K.B_SX, K.B_SY, K.B_SZ):
    b0[f * B:(f + 1) * B] = 1e-8 * rng.normal(size=B)
def make_loop(law):
    @njit
    def loop(b, reps):
        for _ in range(reps):
            law(b, np.uint64(B), 2.3e9, 1.0e9, 0.6, 0.3, 1.3e-7)
    return loop
loops = {"old": make_loop(old._law_block), "new": make_loop(new._law_block)}
res = {}
for name, lp in loops.items():
    b = b0.copy(); lp(b, 1); res[name] = b
print("max rel diff of the results", np.max(np.abs(res["old"][K.B_FX*B:] - res["new"][K.B_FX*B:]) / (np.abs(res["old"][K.B_FX*B:]) + 1e-30)))
ratios = []; best = {"old": 1e9, "new": 1e9}
for rnd in range(15):
    t = {}
    for name, lp in loops.items():
        b = b0.copy(); t0 = time.perf_counter(); lp(b, 2000); t[name] = (time.perf_counter() - t0) / 2000 / B * 1e9
        best[name] = min(best[name], t[name])
    ratios.append(t["old"] / t["new"])
print(f"law ns per pair: old {best['old']:.2f}, new {best['new']:.2f}; speed-up median {np.median(ratios):.3f} ({min(ratios):.2f}-{max(ratios):.2f})")
