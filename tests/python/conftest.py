"""Shared pieces of the Python module's tests: band-limited blob volumes with their closed-form
projections, relative errors, and the fvr command line (FVR_CLI) to compare against."""

import os
import subprocess

import numpy as np
import pytest


def rel_max(a, b):
    """max |a - b| / max |b| (docs/conventions.md: relative L-infinity)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


class Blobs:
    """Gaussian blobs on a grid: every standard deviation >= 2.2 spacings, every centre >= 6
    standard deviations inside the box (docs/conventions.md), sampled in [z, y, x] order."""

    def __init__(self, size, spacing, origin, count=3, seed=1):
        rng = np.random.default_rng(seed)
        self.size = tuple(size)  # (nx, ny, nz)
        self.spacing = np.array(spacing, dtype=np.float64)
        self.origin = np.array(origin, dtype=np.float64)
        extent = (np.array(size) - 1) * self.spacing
        self.blobs = []
        for _ in range(count):
            sigma = self.spacing.max() * rng.uniform(2.3, 2.8)
            sigma = min(sigma, extent.min() / 14)
            sigma = max(sigma, 2.2 * self.spacing.max())
            lo = self.origin + 6 * sigma
            hi = self.origin + extent - 6 * sigma
            mean = lo + rng.uniform(0, 1, 3) * np.maximum(hi - lo, 0)
            amplitude = rng.uniform(0.5, 1.5)
            self.blobs.append((amplitude, mean, sigma))

    def volume(self):
        nx, ny, nz = self.size
        x = self.origin[0] + self.spacing[0] * np.arange(nx)
        y = self.origin[1] + self.spacing[1] * np.arange(ny)
        z = self.origin[2] + self.spacing[2] * np.arange(nz)
        zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
        v = np.zeros((nz, ny, nx))
        for a, m, s in self.blobs:
            r2 = (xx - m[0]) ** 2 + (yy - m[1]) ** 2 + (zz - m[2]) ** 2
            v += a * np.exp(-0.5 * r2 / s**2)
        return v.astype(np.float32)

    def projection(self, view):
        """The closed-form line integrals of every pixel of an fvr.View, (H, W)."""
        w, h = view.size
        ps = view.pixel_spacing
        c, right, up = (np.array(t) for t in (view.center, view.right, view.up))
        d = np.array(view.view_dir)
        cols = (np.arange(w) - (w - 1) / 2) * ps
        rows = (np.arange(h) - (h - 1) / 2) * ps
        p = (c[None, None, :] + cols[None, :, None] * right[None, None, :]
             - rows[:, None, None] * up[None, None, :])
        out = np.zeros((h, w))
        for a, m, s in self.blobs:
            r = p - m
            along = r @ d
            perp2 = np.sum(r * r, axis=-1) - along**2
            out += a * np.sqrt(2 * np.pi) * s * np.exp(-0.5 * perp2 / s**2)
        return out


@pytest.fixture
def cli():
    """Runs the fvr command line (FVR_CLI, default build/fvr) and checks its exit status."""
    path = os.environ.get("FVR_CLI", os.path.join("build", "fvr"))
    if not os.path.exists(path):
        pytest.skip("the fvr command line is not built (set FVR_CLI)")

    def run(*args):
        done = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done

    return run
