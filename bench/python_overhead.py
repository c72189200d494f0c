#!/usr/bin/env python3
"""The overhead of a Python call over the C++ call: Spectrum.project of one 512 x 512 view of
the 256^3 blob phantom, the median of the calls from Python against the median of the calls
timed in C++ (Spectrum._time_project) on the same spectrum and view, in alternating rounds of N
calls on each side.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--size 256] [--image 512]
        [--n 60] [--rounds 5] [--threads 0] [-o bench/results/python-overhead-vm.txt]

--size is the phantom's side, --image the image's side, --n the calls per round on each side
(Python and C++), --rounds the alternating rounds.
"""

import argparse
import os
import platform
import statistics
import time

import fvr


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=int, default=256, help="phantom side (voxels)")
    p.add_argument("--image", type=int, default=512, help="image side (pixels)")
    p.add_argument("--n", type=int, default=60, help="calls per round and side")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=0, help="0: all cores")
    p.add_argument("-o", "--output", help="append the result to this file")
    a = p.parse_args()

    volume, geometry = fvr.phantom("blobs", a.size)
    t0 = time.perf_counter()
    s = fvr.Spectrum(volume, spacing=geometry["spacing"], origin=geometry["origin"],
                     tolerance=0, threads=a.threads)
    prepare = time.perf_counter() - t0
    view = s.view(view_dir=(1, 1, -0.3), size=(a.image, a.image))
    for _ in range(5):  # warm the plans and caches
        s.project(view)

    python, cpp = [], []
    for _ in range(a.rounds):
        for _ in range(a.n):
            t = time.perf_counter()
            s.project(view)
            python.append(time.perf_counter() - t)
        cpp += s._time_project(view, a.n)
    py_ms = 1e3 * statistics.median(python)
    cpp_ms = 1e3 * statistics.median(cpp)
    overhead = 100 * (py_ms - cpp_ms) / cpp_ms

    threads = s.threads
    lines = [
        f"python_overhead: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{os.cpu_count()} CPUs ({cpu_name()}), {threads} thread{'s' if threads > 1 else ''}",
        f"  volume blobs {a.size}^3, spectrum {s.kernel} (default settings), "
        f"prepared in {prepare:.2f} s",
        f"  one {a.image}x{a.image} view, {a.rounds} rounds of {a.n} calls each side",
        f"  C++ Spectrum::project median {cpp_ms:.3f} ms, Python Spectrum.project median "
        f"{py_ms:.3f} ms: overhead {overhead:+.2f}%",
    ]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if a.output:
        with open(a.output, "a") as f:
            f.write(text)


if __name__ == "__main__":
    main()
