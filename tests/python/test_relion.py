"""RELION itself as the peer (Debian's relion package): relion_project's images of a blob map at
random orientations and shifts against fvr render's of the same map and STAR file, and both
against the closed form. The pose's pixels are computed here from RELION's definitions alone
(docs/cryo-em.md), not from fvr. Skipped where relion_project is not installed."""

import math
import os
import shutil
import struct
import subprocess

import numpy as np
import pytest

import fvr
import cryo_particles
from conftest import Blobs
from cryo_particles import euler

pytestmark = pytest.mark.skipif(shutil.which("relion_project") is None,
                                reason="relion_project (Debian package relion) is not installed")

N = 48


def truth(blobs, pose):
    return truth_of(blobs, pose, N)


def truth_of(blobs, pose, n):
    """Line integrals through RELION's pixels of an n x n image of an n^3 map: the map's centre
    voxel n/2 plus the shift plus (i - n/2, j - n/2) along the matrix's first two rows, along
    its third."""
    rot, tilt, psi, ox, oy = pose
    a = euler(rot, tilt, psi)
    x, y, d = a[0], a[1], a[2]
    i = np.arange(n) - n // 2
    p = (np.full(3, n // 2, dtype=float)[None, None, :]
         + (ox + i)[None, :, None] * x[None, None, :]
         + (oy + i)[:, None, None] * y[None, None, :])
    out = np.zeros((n, n))
    for amp, m, s in blobs.blobs:
        r = p - m
        along = r @ d
        out += amp * math.sqrt(2 * math.pi) * s * np.exp(-0.5 * (np.sum(r * r, -1) - along**2) / s**2)
    return out


def read_mrc(path):
    """An MRC stack's float32 images, (nz, ny, nx), the file's first row first."""
    data = open(path, "rb").read()
    nx, ny, nz, mode = struct.unpack("<4i", data[:16])
    assert mode == 2
    extended = struct.unpack("<i", data[92:96])[0]
    return np.frombuffer(data[1024 + extended:], "<f4").reshape(nz, ny, nx).astype(np.float64)


def write_star(path, poses, n=N):
    cryo_particles.write_star(path, poses, [(20000, 20000, 0)] * len(poses), n, 1.0,
                              stack="none.mrcs")


def relion_project(cwd, star, out):
    subprocess.run(["relion_project", "--i", "map.mrc", "--ang", star, "--o", out, "--angpix", "1"],
                   cwd=cwd, check=True, capture_output=True)


def test_fvr_equals_relion_within_relions_own_error(tmp_path, cli):
    seed = int(os.environ.get("FVR_PY_SEED", "35"))
    rng = np.random.default_rng(seed)
    blobs = Blobs((N, N, N), (1, 1, 1), (0, 0, 0), count=4, seed=seed)
    fvr.write_volume(str(tmp_path / "map.mrc"), blobs.volume(), spacing=(1, 1, 1), origin=(0, 0, 0))
    poses = [(float(rng.uniform(-180, 180)), float(rng.uniform(0, 180)), float(rng.uniform(-180, 180)),
              float(rng.uniform(-4, 4)), float(rng.uniform(-4, 4))) for _ in range(10)]
    write_star(tmp_path / "p.star", poses)
    relion_project(tmp_path, "p.star", "rel")
    cli("render", tmp_path / "map.mrc", "--geometry", tmp_path / "p.star", "--stack",
        tmp_path / "f.mrcs", "--tolerance", "1e-5", "-q")
    rel, ours = read_mrc(tmp_path / "rel.mrcs"), read_mrc(tmp_path / "f.mrcs")
    assert rel.shape == ours.shape == (len(poses), N, N)
    for k, pose in enumerate(poses):
        t = truth(blobs, pose)
        peak = np.max(np.abs(t))
        e_relion = np.max(np.abs(rel[k] - t)) / peak
        e_fvr = np.max(np.abs(ours[k] - t)) / peak
        apart = np.max(np.abs(ours[k] - rel[k])) / peak
        assert e_fvr <= 2e-5, (seed, k, e_fvr)
        assert e_relion < 0.05, (seed, k, e_relion)  # a wrong convention is of order 1
        assert apart <= e_relion + e_fvr, (seed, k, apart, e_relion)
        assert e_fvr < e_relion / 50, (seed, k, e_fvr, e_relion)

    # fvr's STAR file is RELION's: relion_project reads it to the same images, and fvr reads
    # RELION's (its stack's third spacing 0) to back-project them
    relion_project(tmp_path, "f.star", "again")
    assert np.max(np.abs(read_mrc(tmp_path / "again.mrcs") - rel)) <= 1e-5 * np.max(np.abs(rel))
    cli("backproject", "--geometry", tmp_path / "rel.star", "-o", tmp_path / "b_rel.mrc", "-q")
    cli("backproject", "--geometry", tmp_path / "f.star", "-o", tmp_path / "b_f.mrc", "-q")
    b_rel, _ = fvr.read_volume(str(tmp_path / "b_rel.mrc"))
    b_f, _ = fvr.read_volume(str(tmp_path / "b_f.mrc"))
    assert np.max(np.abs(b_rel - b_f)) <= 0.05 * np.max(np.abs(b_f))
