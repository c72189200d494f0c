"""fvr reconstruct against RELION's relion_reconstruct on particles with CTFs: a map of Gaussian
blobs, closed-form projections at random orientations and shifts, each through its own CTF
(random defocus, 300 kV) and with white noise of one level, the images' mean variance over
it a stated SNR, one STAR file for both tools,
each run as a whole process. Errors against the true map: the relative L2 in the sphere of
radius N/2 - 2 about the box centre, and where the Fourier shell correlation with it falls
below 0.5 and 0.143 (docs/cryo-em.md).

    PYTHONPATH=build/python:tests/python python3 bench/relion_reconstruct.py [N] [PARTICLES] [SNR]
"""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import fvr
from cryo_particles import particles


def read_map(path):
    v, _ = fvr.read_volume(path)
    return np.asarray(v, np.float64)


def sphere_error(v, truth):
    n = truth.shape[0]
    z, y, x = np.meshgrid(*(np.arange(n) - n // 2,) * 3, indexing="ij")
    inside = x * x + y * y + z * z <= (n / 2 - 2) ** 2
    return float(np.linalg.norm((v - truth)[inside]) / np.linalg.norm(truth[inside]))


def fsc_resolution(v, truth, ps):
    """Where the FSC with the truth first falls below 0.5 and 0.143, in Å (Nyquist if never)."""
    n = truth.shape[0]
    a, b = np.fft.fftn(v), np.fft.fftn(truth)
    f = np.fft.fftfreq(n)
    r = np.sqrt(f[:, None, None] ** 2 + f[None, :, None] ** 2 + f[None, None, :] ** 2) * n
    shell = np.rint(r).astype(int).ravel()
    num = np.bincount(shell, (a * np.conj(b)).real.ravel())
    den = np.sqrt(np.bincount(shell, (np.abs(a) ** 2).ravel()) *
                  np.bincount(shell, (np.abs(b) ** 2).ravel()))
    fsc = num[1:n // 2] / np.maximum(den[1:n // 2], 1e-300)
    out = []
    for level in (0.5, 0.143):
        below = np.nonzero(fsc < level)[0]
        shell_at = below[0] + 1 if below.size else n // 2
        out.append(n * ps / shell_at)
    return out


def run(cmd, cwd):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 128
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    snr = float(sys.argv[3]) if len(sys.argv) > 3 else 0.1
    ps = 2.0
    fvr_cli = os.environ.get("FVR_CLI", os.path.abspath("build/fvr"))
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        truth = particles(n, count, snr, ps, 2026, d)
        made = time.perf_counter() - t0
        rows = []
        # RELION's projections are sums over voxels, fvr's (and these images) line integrals in
        # Å: its map of them is the pixel size times too large, and is divided by it here
        relion = ["relion_reconstruct", "--i", "particles.star", "--o", "relion.mrc", "--ctf"]
        t = run(relion, d)
        rows.append(("relion_reconstruct --ctf", t, read_map(os.path.join(d, "relion.mrc")) / ps))
        if shutil.which("relion_reconstruct_mpi") and shutil.which("mpirun"):
            t = run(["mpirun", "-n", "2", "relion_reconstruct_mpi"] + relion[1:4] + ["relion2.mrc", "--ctf"], d)
            rows.append(("mpirun -n 2 relion_reconstruct_mpi --ctf", t,
                         read_map(os.path.join(d, "relion2.mrc")) / ps))
        for threads in ("1", "2"):
            t = run([fvr_cli, "reconstruct", "--geometry", "particles.star", "-o", f"f{threads}.mrc",
                     "--method", "fourier", "--ctf", "--threads", threads, "-q"], d)
            rows.append((f"fvr reconstruct --method fourier --ctf --threads {threads}", t,
                         read_map(os.path.join(d, f"f{threads}.mrc"))))
        print(f"a {n}^3 map from {count} particles of {n}^2 at {ps:g} Å with CTFs (defocus 1-3 µm, "
              f"300 kV) and noise at SNR {snr:g} (made in {made:.0f} s)")
        print("| tool | seconds | relative L2 in the sphere | at its best scale | FSC 0.5 | FSC 0.143 |")
        print("|---|---|---|---|---|---|")
        for name, seconds, v in rows:
            r5, r143 = fsc_resolution(v, truth, ps)
            best = float(np.sum(v * truth) / np.sum(v * v))
            print(f"| {name} | {seconds:.1f} | {sphere_error(v, truth):.3g} | "
                  f"{sphere_error(best * v, truth):.3g} | {r5:.2f} Å | {r143:.2f} Å |")


if __name__ == "__main__":
    main()
