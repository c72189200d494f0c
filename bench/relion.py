"""fvr against RELION's relion_project on a map of Gaussian blobs whose projections are known in
closed form: the same STAR file of random orientations and shifts, both tools as whole
processes on one thread, the error of every image against the closed form (docs/cryo-em.md).

    PYTHONPATH=build/python:tests/python python3 bench/relion.py [N] [VIEWS]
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
from test_relion import read_mrc, truth_of, write_star


def run(cmd, cwd):
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - t0


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 128
    views = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    fvr_cli = os.environ.get("FVR_CLI", os.path.abspath("build/fvr"))
    rng = np.random.default_rng(2026)
    blobs = Blobs((n, n, n), (1, 1, 1), (0, 0, 0), count=6, seed=2026)
    poses = [(float(rng.uniform(-180, 180)), math.degrees(math.acos(rng.uniform(-1, 1))),
              float(rng.uniform(-180, 180)), float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
             for _ in range(views)]
    with tempfile.TemporaryDirectory() as d:
        fvr.write_volume(os.path.join(d, "map.mrc"), blobs.volume(), spacing=(1, 1, 1),
                         origin=(0, 0, 0))
        write_star(os.path.join(d, "p.star"), poses, n)
        t_rel = run(["relion_project", "--i", "map.mrc", "--ang", "p.star", "--o", "rel",
                     "--angpix", "1"], d)
        rows = [("relion_project", t_rel, read_mrc(os.path.join(d, "rel.mrcs")))]
        for tol in ("1e-2", "1e-3", "1e-5"):
            t = run([fvr_cli, "render", "map.mrc", "--geometry", "p.star", "--stack", f"f{tol}.mrcs",
                     "--tolerance", tol, "--threads", "1", "-q"], d)
            rows.append((f"fvr render --tolerance {tol}", t, read_mrc(os.path.join(d, f"f{tol}.mrcs"))))
        print(f"{views} projections of a {n}^3 map at {n}^2, one thread each")
        print("| tool | seconds | median error | worst error |")
        print("|---|---|---|---|")
        truths = [truth_of(blobs, pose, n) for pose in poses]
        for name, seconds, stack in rows:
            errors = [np.max(np.abs(stack[k] - t)) / np.max(np.abs(t)) for k, t in enumerate(truths)]
            print(f"| {name} | {seconds:.2f} | {np.median(errors):.2e} | {max(errors):.2e} |")


if __name__ == "__main__":
    main()
