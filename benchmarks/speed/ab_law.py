"""The contact law of another commit against this one, on one block of pairs.

    python benchmarks/speed/ab_law.py COMMIT [--rounds 15] [--calls 2000]

Both versions of ``kernels._law_block`` run on the same block of BLOCK touching pairs
(random but realistic: grit-46 radii, overlaps up to 1e-3 of the distance, small
velocities and histories), in alternating rounds of ``--calls`` calls. Printed: the
largest relative difference of their results, the best time per pair of each and the
median and range of the per-round speed-ups. The law alone, without the loads and
stores around it, so that a change to it is measured without the noise of the whole
engine.

Takes about a minute: the other commit's law is compiled, then rounds of a few seconds.
"""

import argparse
import time

import numpy as np
from numba import njit

import virtualwheel.dem.kernels as new

from _commit import module_of_commit

ap = argparse.ArgumentParser()
ap.add_argument("commit")
ap.add_argument("--rounds", type=int, default=15)
ap.add_argument("--calls", type=int, default=2000)
a = ap.parse_args()

old = module_of_commit(a.commit, "dem.kernels")

K = new
B = K.BLOCK
R = 1.7e-4  # m, a grit-46 composite particle's radius
DENSITY = 4.0e3  # kg/m³
LAW = (2.3e9, 1.0e9, 0.6, 0.3, 1.3e-7)  # E*, G* (Pa), alpha, mu, dt (s)
rng = np.random.default_rng(0)
ri = R * (0.8 + 0.4 * rng.random(B))
rj = R * (0.8 + 0.4 * rng.random(B))
dist = (ri + rj) * (1 - 1e-3 * rng.random(B))
n = rng.normal(size=(B, 3))
n /= np.linalg.norm(n, axis=1)[:, None]
fields = {K.B_DX: n[:, 0] * dist, K.B_DY: n[:, 1] * dist, K.B_DZ: n[:, 2] * dist,
          K.B_RI: ri, K.B_RJ: rj, K.B_MI: DENSITY * 4.19 * ri ** 3,
          K.B_MJ: DENSITY * 4.19 * rj ** 3}
fields.update({f: 1e-3 * rng.normal(size=B) for f in (K.B_VX, K.B_VY, K.B_VZ, K.B_WX, K.B_WY,
                                                        K.B_WZ)})
fields.update({f: 1e-8 * rng.normal(size=B) for f in (K.B_SX, K.B_SY, K.B_SZ)})


def block_of(mod):
    """The block laid out for ``mod``'s kernels: fields BLOCK apart, or STRIDE where
    the fields are padded."""
    stride = getattr(mod, "STRIDE", mod.BLOCK)
    b = np.zeros(K.BLOCK_FIELDS * stride)
    for f, v in fields.items():
        b[f * stride:f * stride + B] = v
    return b, stride


def make_loop(law):
    @njit
    def loop(b, calls):
        for _ in range(calls):
            law(b, np.uint64(B), *LAW)
    return loop


mods = {"old": old, "new": new}
loops = {name: make_loop(mod._law_block) for name, mod in mods.items()}
res = {}
for name, loop in loops.items():
    b, stride = block_of(mods[name])
    loop(b, 1)
    res[name] = np.concatenate([b[f * stride:f * stride + B]
                                for f in range(K.B_FX, K.BLOCK_FIELDS)])
diff = np.max(np.abs(res["old"] - res["new"]) / (np.abs(res["old"]) + 1e-30))
print(f"largest relative difference of the results {diff:.2e}")
ratios = []
best = dict.fromkeys(loops, np.inf)
for _ in range(a.rounds):
    t = {}
    for name, loop in loops.items():
        b = block_of(mods[name])[0]
        t0 = time.perf_counter()
        loop(b, a.calls)
        t[name] = (time.perf_counter() - t0) / a.calls / B * 1e9
        best[name] = min(best[name], t[name])
    ratios.append(t["old"] / t["new"])
print(f"the law, ns per pair: old {best['old']:.2f}, new {best['new']:.2f}; speed-up median "
      f"{np.median(ratios):.3f} ({min(ratios):.2f}-{max(ratios):.2f})")
