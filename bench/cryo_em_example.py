"""The worked example of docs/cryo-em.md: a map and a STAR file of particles -> fvr's
projections through their CTFs -> reconstructions from them, each step a whole fvr process,
its time and the reconstruction's error against the map printed.

    PYTHONPATH=build/python:tests/python python3 bench/cryo_em_example.py [N] [PARTICLES]
"""

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import fvr
from conftest import Blobs
from cryo_particles import write_star
from relion_reconstruct import fsc_resolution, read_map, sphere_error


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 96
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    ps = 2.0
    fvr_cli = os.environ.get("FVR_CLI", os.path.abspath("build/fvr"))
    rng = np.random.default_rng(35)
    with tempfile.TemporaryDirectory() as d:
        blobs = Blobs((n, n, n), (ps, ps, ps), (0, 0, 0), count=8, seed=35)
        truth = blobs.volume()
        fvr.write_volume(os.path.join(d, "map.mrc"), truth, spacing=(ps, ps, ps), origin=(0, 0, 0))
        poses = [(float(rng.uniform(-180, 180)), math.degrees(math.acos(rng.uniform(-1, 1))),
                  float(rng.uniform(-180, 180)), float(rng.uniform(-3, 3)) * ps,
                  float(rng.uniform(-3, 3)) * ps) for _ in range(count)]
        ctfs = []
        for _ in range(count):
            du = float(rng.uniform(1e4, 3e4))
            ctfs.append((du, du - float(rng.uniform(0, 500)), float(rng.uniform(0, 180))))
        write_star(os.path.join(d, "particles.star"), poses, ctfs, n, ps)
        steps = [
            ["render", "map.mrc", "--geometry", "particles.star", "--ctf", "--stack", "proj.mrcs"],
            ["reconstruct", "--geometry", "proj.star", "--ctf", "--method", "fourier", "-o",
             "fourier.mrc"],
            ["reconstruct", "--geometry", "proj.star", "--ctf", "--method", "cg", "--iterations",
             "10", "-o", "cg.mrc"],
        ]
        print(f"a {n}^3 map at {ps:g} Å, {count} particles of {n}^2 (defocus 1-3 µm, 300 kV)")
        print("| step | seconds | relative L2 in the sphere | FSC 0.5 | FSC 0.143 |")
        print("|---|---|---|---|---|")
        for step in steps:
            t0 = time.perf_counter()
            subprocess.run([fvr_cli] + step + ["-q"], cwd=d, check=True, capture_output=True)
            seconds = time.perf_counter() - t0
            if step[0] == "render":
                print(f"| `fvr {' '.join(step)}` | {seconds:.1f} | | | |")
                continue
            v = read_map(os.path.join(d, step[-1]))
            r5, r143 = fsc_resolution(v, truth, ps)
            print(f"| `fvr {' '.join(step)}` | {seconds:.1f} | {sphere_error(v, truth):.3g} | "
                  f"{r5:.2f} Å | {r143:.2f} Å |")


if __name__ == "__main__":
    main()
