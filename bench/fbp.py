"""The peer: filtered back-projection slice by slice with scikit-image's iradon (ramp filter)
of an fvr stack whose views orbit the z axis, onto the grid of a volume.

    fbp.py STACK.mha --geometry VIEWS.json --like VOLUME.mha -o OUT.mha [--processes P]

Geometry (docs/conventions.md, "Views"): pixel (a, b) of a view lies at
c + (a - (W-1)/2) ps right - (b - (H-1)/2) ps up', right = d x up'. With up' = +-z, row b of
every view is one z slice, and the column coordinate of a point is u = (p - c) . right.
iradon (skimage 0.19) puts image pixel (row r, column q) at t = x cos(theta) - y sin(theta),
x = q - n//2, y = r - n//2, on the detector index t + W//2. So an image indexed [y, x] takes
theta = atan2(-right.y, right.x), and each view is shifted by the sub-pixel offset between
fvr's centre (W-1)/2 at c and iradon's W//2 at voxel n//2 (a Fourier shift: exact for the
band-limited projection)."""
import argparse
import json
import math
import multiprocessing
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mha  # noqa: E402


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def sinograms(stack, views, ps, grid_size, spacing, origin):
    """The sinograms [z, detector, view] of the stack for iradon, and the angles (degrees)."""
    nviews, height, width = stack.shape
    nx, ny, nz = grid_size
    if not (abs(spacing[0] - ps) < 1e-9 * ps and abs(spacing[1] - ps) < 1e-9 * ps
            and abs(spacing[2] - ps) < 1e-9 * ps):
        raise SystemExit("fbp: the grid's spacing must equal the pixel spacing")
    if nx != ny:
        raise SystemExit("fbp: the grid's slices must be square")
    theta = np.empty(nviews)
    shifted = np.empty_like(stack, dtype=np.float64)
    rows = np.empty((nviews, nz), dtype=np.int64)
    freq = np.fft.rfftfreq(width)
    for i, v in enumerate(views):
        d = unit(v["view_dir"])
        up = np.asarray(v["up"], dtype=float)
        up = unit(up - np.dot(up, d) * d)
        right = np.cross(d, up)
        c = np.asarray(v["center"], dtype=float)
        if abs(abs(up[2]) - 1) > 1e-9:
            raise SystemExit(f"fbp: view {i} does not orbit the z axis")
        theta[i] = math.degrees(math.atan2(-right[1], right[0]))
        # Column of iradon's detector index m in fvr's view: m + s
        centre = np.array([origin[0] + (nx // 2) * ps, origin[1] + (ny // 2) * ps])
        s = np.dot(centre - c[:2], right[:2]) / ps + (width - 1) / 2 - width // 2
        spectrum = np.fft.rfft(stack[i].astype(np.float64), axis=1)
        shifted[i] = np.fft.irfft(spectrum * np.exp(2j * np.pi * freq * s), n=width, axis=1)
        # Row of each z slice: b = (H-1)/2 - (z - c_z) up'_z / ps
        z = origin[2] + np.arange(nz) * ps
        b = (height - 1) / 2 - (z - c[2]) * up[2] / ps
        if np.max(np.abs(b - np.round(b))) > 1e-6 or b.min() < -1e-6 or b.max() > height - 1 + 1e-6:
            raise SystemExit(f"fbp: the slices of the grid are not rows of view {i}")
        rows[i] = np.round(b).astype(np.int64)
    # line integrals in pixel units, as iradon expects
    sino = np.empty((nz, width, nviews))
    for i in range(nviews):
        sino[:, :, i] = shifted[i][rows[i], :] / ps
    return sino, theta


_JOB = {}  # the sinograms, angles and slice size; inherited by forked workers


def reconstruct(slices):
    from skimage.transform import iradon
    sino, theta, n = _JOB["sino"], _JOB["theta"], _JOB["n"]
    return np.stack([iradon(sino[k], theta=theta, output_size=n, filter_name="ramp",
                            interpolation="linear", circle=False) for k in slices])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("stack")
    p.add_argument("--geometry", required=True)
    p.add_argument("--like", required=True)
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--processes", type=int, default=1)
    a = p.parse_args()
    start = time.perf_counter()
    stack, _, _ = mha.read(a.stack)
    with open(a.geometry) as f:
        geometry = json.load(f)
    like, spacing, origin = mha.read(a.like)
    nz, ny, nx = like.shape
    views = geometry["views"]
    if stack.shape != (len(views), geometry["size"][1], geometry["size"][0]):
        raise SystemExit("fbp: the stack's size disagrees with the geometry")
    sino, theta = sinograms(stack, views, geometry["pixel_spacing"], (nx, ny, nz), spacing,
                            origin)
    _JOB.update(sino=sino, theta=theta, n=nx)
    if a.processes > 1:
        chunks = np.array_split(np.arange(nz), a.processes)
        with multiprocessing.get_context("fork").Pool(a.processes) as pool:
            volume = np.concatenate(pool.map(reconstruct, chunks))
    else:
        volume = reconstruct(range(nz))
    mha.write(a.output, volume, spacing, origin)
    print(json.dumps({"method": "fbp", "processes": a.processes,
                      "seconds": time.perf_counter() - start}), file=sys.stderr)


if __name__ == "__main__":
    main()
