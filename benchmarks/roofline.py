"""This CPU's limits as Taichi sees them (f64, fast_math off, as the engine runs):

    python -m benchmarks.roofline [--threads 2]

* stream triad ``a[i] = b[i] + s * c[i]`` over 3 arrays of 1 MiB (L2), 24 MiB and 768 MiB
  (beyond any cache worth counting) each: bytes moved / time (24 B per element, counting
  the write as one transfer);
* ``dependent``: one long chain of multiply-adds per element (latency bound, like the
  serial frame algebra of one bond);
* ``independent``: 8 independent chains per element (what out-of-order scalar code can
  reach; LLVM does not vectorise across Taichi loop iterations here with fast_math off);
* ``div_sqrt``: a chain of a division and a square root per iteration (the normalisations).

Times are CPU times of this process (``time.process_time``), which a shared machine's
load perturbs far less than wall time; with 2 threads they are divided by 2.
"""
import argparse
import json
import os
import sys
import time


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--json")
    args = p.parse_args(argv)
    from taichi_gcm.engine import backend
    backend.init("cpu", threads=args.threads)
    import numpy as np
    import taichi as ti

    nd1 = ti.types.ndarray(dtype=ti.f64, ndim=1)

    @ti.kernel
    def triad(a: nd1, b: nd1, c: nd1, s: ti.f64):
        for i in range(a.shape[0]):
            a[i] = b[i] + s * c[i]

    @ti.kernel
    def dependent(a: nd1, reps: ti.i32):
        for i in range(a.shape[0]):
            x = a[i]
            for _ in range(reps):
                x = x * 0.999999 + 1e-7
            a[i] = x

    @ti.kernel
    def independent(a: nd1, reps: ti.i32):
        for i in range(a.shape[0]):
            x0 = a[i]
            x1, x2, x3, x4, x5, x6, x7 = x0 + 1, x0 + 2, x0 + 3, x0 + 4, x0 + 5, x0 + 6, x0 + 7
            for _ in range(reps):
                x0 = x0 * 0.999999 + 1e-7
                x1 = x1 * 0.999999 + 1e-7
                x2 = x2 * 0.999999 + 1e-7
                x3 = x3 * 0.999999 + 1e-7
                x4 = x4 * 0.999999 + 1e-7
                x5 = x5 * 0.999999 + 1e-7
                x6 = x6 * 0.999999 + 1e-7
                x7 = x7 * 0.999999 + 1e-7
            a[i] = x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7

    @ti.kernel
    def div_sqrt(a: nd1, reps: ti.i32):
        for i in range(a.shape[0]):
            x = a[i] + 2.0
            for _ in range(reps):
                x = ti.sqrt(3.0 + 1.0 / x)
            a[i] = x

    def cpu_time(fn, n_calls):
        fn(); ti.sync()
        best = 1e30
        for _ in range(3):
            c0 = time.process_time()
            for _ in range(n_calls):
                fn()
            ti.sync()
            best = min(best, (time.process_time() - c0) / n_calls)
        return best / args.threads        # per-thread CPU time -> elapsed on an idle machine

    out = dict(threads=args.threads, load=os.getloadavg()[0], stream_GBps={}, gflops={})
    for label, mib in (("L2 1 MiB", 1), ("24 MiB", 24), ("DRAM 768 MiB", 768)):
        n = mib * 2 ** 20 // 8
        arrs = [ti.ndarray(ti.f64, n) for _ in range(3)]
        for x in arrs:
            x.from_numpy(np.ones(n))
        calls = max(2, int(2000 / mib))
        t = cpu_time(lambda: triad(arrs[0], arrs[1], arrs[2], 0.5), calls)
        out["stream_GBps"][label] = 24 * n / t / 1e9
        del arrs
    n, reps = 1 << 16, 2000
    a = ti.ndarray(ti.f64, n)
    a.from_numpy(np.ones(n))
    out["gflops"]["dependent"] = 2 * n * reps / cpu_time(lambda: dependent(a, reps), 3) / 1e9
    out["gflops"]["independent"] = 16 * n * reps / cpu_time(lambda: independent(a, reps), 3) / 1e9
    t = cpu_time(lambda: div_sqrt(a, reps // 4), 3)
    out["div_sqrt_ns"] = t / (n * (reps // 4)) * 1e9 * args.threads   # latency of one div + sqrt
    out["load_end"] = os.getloadavg()[0]
    for k, v in out["stream_GBps"].items():
        print(f"stream triad {k:14s} {v:8.1f} GB/s ({args.threads} thread(s))")
    for k, v in out["gflops"].items():
        print(f"f64 multiply-add, {k:12s} {v:8.2f} GFLOP/s ({args.threads} thread(s))")
    print(f"divide + sqrt chain: {out['div_sqrt_ns']:.1f} ns per pair (one thread)")
    print("ROOFLINE " + json.dumps(out))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
