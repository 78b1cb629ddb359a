"""Where the engine's compiled code spends its time, instruction by instruction.

    python benchmarks/speed/profile_jit.py [--steps 4000] [--threads 1] [--top 12] [--listing 0]

This VM has no hardware counters, but ``perf record -e cpu-clock`` samples the
instruction pointer on a timer. The script runs itself under perf on the standard
bed of throughput.py (benchmarks/out/bed-25.npz), pressing it for ``--steps`` steps;
at the end the child dumps the process's anonymous executable memory (numba's
compiled code) from /proc/self/maps. The parent then disassembles the dumps with
objdump and prints the loops (backward jumps) with the most samples, and the
hottest instructions in them (every instruction of a loop up to ``--listing``
instructions long). Needs perf and objdump (binutils) on the PATH.

Takes a few minutes: a press of ``--steps`` steps under the sampler, then the
disassembly of the hot code.
"""

import argparse
import bisect
import collections
import ctypes
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def child(steps: int, threads: int, out: Path) -> None:
    import numpy as np

    import virtualwheel.dem.engine as E
    from virtualwheel.checkpoints import unpack
    from virtualwheel.mix import mix_of
    from virtualwheel.spec import parse_marking

    mix = mix_of(parse_marking("A46K5V"))
    z = np.load(ROOT / "benchmarks" / "out" / "bed-25.npz")
    side = float(z["side"])
    cp = unpack(E.EngineCheckpoint, z, "")
    dt = E.stable_time_step(float(cp.radii.min()), mix.particle_density, mix.law)
    sim = E.Simulation(E.Box(side, side, 4 * side), mix.law, mix.particle_density, dt,
                       E.EngineSettings(skin=0.05 * mix.mean_particle_diameter, threads=threads))
    sim.restore(cp)
    sim.set_plate(float(np.max(sim.x[:, 2] + sim.radius)) - 0.02 * mix.mean_particle_diameter,
                  -0.2)
    sim.run(steps)
    for line in open("/proc/self/maps"):
        parts = line.split()
        if "x" in parts[1] and len(parts) < 6:  # anonymous and executable: JIT code
            lo, hi = (int(v, 16) for v in parts[0].split("-"))
            (out / f"jit_{lo:x}.bin").write_bytes(ctypes.string_at(lo, hi - lo))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--listing", type=int, default=0,
                    help="print every instruction of the loops up to this size (instructions)")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.steps, a.threads, a.child)
        return
    for tool in ("perf", "objdump"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} is not on the PATH")
    tmp = Path(tempfile.mkdtemp(prefix="vw-prof-"))
    data = tmp / "perf.data"
    subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", "10000", "-o", str(data),
                    sys.executable, __file__, "--steps", str(a.steps), "--threads",
                    str(a.threads), "--child", str(tmp)], check=True)
    ips = collections.Counter(
        int(f, 16) for f in subprocess.run(["perf", "script", "-i", str(data), "-F", "ip"],
                                           capture_output=True, text=True).stdout.split())
    total = sum(ips.values())
    rows = []
    for f in sorted(tmp.glob("jit_*.bin")):
        base = int(f.stem[4:], 16)
        asm = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64",
                              f"--adjust-vma={base:#x}", str(f)],
                             capture_output=True, text=True).stdout
        for line in asm.splitlines():
            m = re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)", line)
            if m:
                rows.append((int(m.group(1), 16), m.group(2).strip()))
    rows.sort()
    addrs = [r[0] for r in rows]
    in_jit = sum(ips.get(x, 0) for x in addrs)
    print(f"{total} samples, {100 * in_jit / max(total, 1):.1f} % in compiled code")
    loops = []
    for at, ins in rows:
        m = re.match(r"j\w+\s+0x([0-9a-f]+)", ins)
        if m and int(m.group(1), 16) < at:
            lo, hi = bisect.bisect_left(addrs, int(m.group(1), 16)), bisect.bisect_right(addrs, at)
            loops.append((sum(ips.get(x, 0) for x in addrs[lo:hi]), lo, hi))
    for count, lo, hi in sorted(loops, reverse=True)[:a.top]:
        print(f"\n{100 * count / total:5.1f} %  loop {addrs[lo]:x}-{addrs[hi - 1]:x}")
        hot = range(lo, hi) if hi - lo <= a.listing else \
            sorted(range(lo, hi), key=lambda q: -ips.get(addrs[q], 0))[:6]
        for q in sorted(hot):
            print(f"    {100 * ips.get(addrs[q], 0) / total:5.2f} %  {rows[q][1][:70]}")


if __name__ == "__main__":
    main()
