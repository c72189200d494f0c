"""RELION's relion_reconstruct as the peer of fvr reconstruct through CTFs: particles of a blob
map made from the closed form (cryo_particles.py), each through its own CTF and with noise,
one STAR file for both tools; fvr's map must be closer to the true one. Skipped where
relion_reconstruct is not installed."""

import os
import shutil
import subprocess

import numpy as np
import pytest

import fvr
from cryo_particles import particles

pytestmark = pytest.mark.skipif(shutil.which("relion_reconstruct") is None,
                                reason="relion_reconstruct (Debian package relion) is not installed")

N = 48


def sphere_error(v, truth):
    n = truth.shape[0]
    z, y, x = np.meshgrid(*(np.arange(n) - n // 2,) * 3, indexing="ij")
    inside = x * x + y * y + z * z <= (n / 2 - 2) ** 2
    return float(np.linalg.norm((v - truth)[inside]) / np.linalg.norm(truth[inside]))


def test_fvr_reconstructs_closer_to_the_truth_than_relion(tmp_path, cli):
    seed = int(os.environ.get("FVR_PY_SEED", "35"))
    # 1 Å pixels: RELION's voxel sums and fvr's line integrals are then the same numbers
    truth = particles(N, 300, 1.0, 1.0, seed, str(tmp_path), defocus=(2000, 6000))
    subprocess.run(["relion_reconstruct", "--i", "particles.star", "--o", "relion.mrc", "--ctf"],
                   cwd=tmp_path, check=True, capture_output=True)
    cli("reconstruct", "--geometry", tmp_path / "particles.star", "-o", tmp_path / "fvr.mrc",
        "--method", "fourier", "--ctf", "-q")
    rel, _ = fvr.read_volume(str(tmp_path / "relion.mrc"))
    ours, _ = fvr.read_volume(str(tmp_path / "fvr.mrc"))
    e_relion = sphere_error(np.asarray(rel, np.float64), truth)
    e_fvr = sphere_error(np.asarray(ours, np.float64), truth)
    print(f"relative L2 in the sphere: relion_reconstruct {e_relion:.3g}, fvr {e_fvr:.3g}")
    assert e_fvr < 0.5 * e_relion, (seed, e_fvr, e_relion)
    assert e_relion < 2, (seed, e_relion)  # RELION read the same particles
