"""The dot-product test through Python: <A x, y> = <x, A^T y> for fvr.Projector over random
grids and views (seeded; FVR_PY_CASES for more cases, FVR_PY_SEED for another seed)."""

import os

import numpy as np
import pytest

import fvr

CASES = int(os.environ.get("FVR_PY_CASES", "3"))
SEED = int(os.environ.get("FVR_PY_SEED", "20261216"))


def unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def random_case(rng):
    size = tuple(int(n) for n in rng.integers(6, 17, 3))
    spacing = tuple(float(s) for s in rng.uniform(0.6, 1.6, 3))
    origin = tuple(float(o) for o in rng.uniform(-5, 5, 3))
    extent = np.array(size) * np.array(spacing)
    centre = np.array(origin) + (np.array(size) - 1) * np.array(spacing) / 2
    w, h = (int(n) for n in rng.integers(6, 19, 2))
    ps = float(rng.uniform(0.5, 1.5)) * min(spacing)
    views = []
    for _ in range(int(rng.integers(1, 4))):
        d = unit(rng)
        up = unit(rng)
        while abs(d @ up) > 0.95:
            up = unit(rng)
        views.append(fvr.View(view_dir=d, up=up, size=(w, h), pixel_spacing=ps,
                              center=centre + rng.uniform(-0.1, 0.1, 3) * extent))
    kernel = [None, "kaiser-bessel", "trilinear", "hamming-sinc"][int(rng.integers(0, 4))]
    return dict(grid=size, spacing=spacing, origin=origin, views=views, kernel=kernel,
                quadrature="lattice")


def dot_errors(case, dtype, rng):
    precision = "float" if dtype == np.float32 else "double"
    A = fvr.Projector(case["views"], grid=case["grid"], spacing=case["spacing"],
                      origin=case["origin"], kernel=case["kernel"], precision=precision,
                      quadrature=case["quadrature"])
    worst = []
    for lo in (0.0, -1.0):  # x, y >= 0 (sums without cancellation), then signed
        x = rng.uniform(lo, 1, A.volume_shape).astype(dtype)
        y = rng.uniform(lo, 1, A.stack_shape).astype(dtype)
        ax = A.forward(x)
        aty = A.adjoint(y)
        assert ax.dtype == dtype and ax.shape == A.stack_shape
        assert aty.dtype == dtype and aty.shape == A.volume_shape
        lhs = np.sum(ax.astype(np.longdouble) * y)
        rhs = np.sum(x.astype(np.longdouble) * aty)
        if lo == 0:
            scale = abs(lhs)
        else:  # the larger Cauchy-Schwarz bound (tests/adjoint_test.cpp says why)
            def sq(a):
                return np.sum(a.astype(np.longdouble) ** 2)
            scale = np.sqrt(max(sq(ax) * sq(y), sq(x) * sq(aty)))
        worst.append(float(abs(lhs - rhs) / scale))
    return worst


@pytest.mark.parametrize("index", range(CASES))
def test_dot_product(index):
    rng = np.random.default_rng(SEED + index)
    case = random_case(rng)
    for e in dot_errors(case, np.float32, rng):
        assert e <= 1e-6, case
    for e in dot_errors(case, np.float64, rng):
        assert e <= 1e-12, case


@pytest.mark.parametrize("index", range(CASES))
def test_dot_product_on_the_gauss_nodes(index):
    rng = np.random.default_rng(SEED + 1000 + index)
    case = random_case(rng)
    case["quadrature"] = "gauss"
    for e in dot_errors(case, np.float32, rng):
        assert e <= 1e-6, case
    for e in dot_errors(case, np.float64, rng):
        assert e <= 1e-12, case


def test_gauss_spectrum_projects_the_voxel_sums_of_an_axis_view():
    rng = np.random.default_rng(8)
    x = rng.uniform(-1, 1, (8, 9, 10))  # z, y, x: noise, energy up to the Nyquist faces
    s = fvr.Spectrum(x, quadrature="gauss", tolerance=1e-5)
    assert s.settings["quadrature"] == "gauss"
    view = fvr.View(view_dir=(0, 0, 1), up=(0, 1, 0), size=(10, 9), pixel_spacing=1.0,
                    center=(4.5, 4, 3.5))
    truth = x.sum(axis=0)[::-1, ::-1]
    assert np.max(np.abs(s.project(view) - truth)) / np.abs(truth).max() <= 2e-5
    with pytest.raises(ValueError):
        fvr.Spectrum(x, quadrature="simpson")


def test_projector_forward_is_the_projection():
    # A x for one view against the closed-form voxel sum of an axis-aligned view
    rng = np.random.default_rng(5)
    x = rng.uniform(0, 1, (8, 9, 10))  # z, y, x
    view = fvr.View(view_dir=(0, 0, 1), up=(0, 1, 0), size=(10, 9), pixel_spacing=1.0,
                    center=(4.5, 4, 3.5))
    A = fvr.Projector([view], grid=(10, 9, 8), spacing=(1, 1, 1), precision="double",
                      tolerance=1e-6)
    # rays along +z; up = +y so row 0 is the largest y; right = d x up = (-1, 0, 0)
    truth = x.sum(axis=0)[::-1, ::-1]
    assert np.max(np.abs(A.forward(x)[0] - truth)) / truth.max() <= 1e-5
