"""fvr.Ctf, fvr.phase_flip and the ctfs= keyword of Projector, backproject and reconstruct:
the CTF against RELION's definitions written out in cryo_particles.py, the flip against numpy's
transform, the adjoint through CTFs by the dot-product test, and reconstruction through them
against the true volume. FVR_PY_SEED."""

import math
import os

import numpy as np
import pytest

import fvr
from conftest import Blobs
from cryo_particles import ctf as relion_ctf


def rng():
    return np.random.default_rng(int(os.environ.get("FVR_PY_SEED", "36")))


def test_value_is_relions_definition():
    r = rng()
    for _ in range(50):
        du, dv = r.uniform(5000, 30000, 2)
        angle, volts, cs, q0 = r.uniform(-90, 90), r.uniform(100, 300), r.uniform(0, 3), r.uniform(0, 0.3)
        c = fvr.Ctf(du, dv, angle, voltage=volts, cs=cs, amplitude_contrast=q0)
        kx, ky = r.uniform(-0.4, 0.4, 20), r.uniform(-0.4, 0.4, 20)
        expected = relion_ctf(kx, ky, (du, dv, angle, volts, cs, q0))
        assert np.max(np.abs(c.value(kx, ky) - expected)) < 1e-11
    assert fvr.Ctf(1e4).defocus_v == 1e4
    with pytest.raises(ValueError, match="amplitude contrast"):
        fvr.Ctf(1e4, amplitude_contrast=1)


def test_phase_flip_is_numpys_transform_times_the_sign():
    r = rng()
    h, w, ps = 31, 27, 1.3  # odd: no Nyquist row or column, whose sign an astigmatic CTF splits
    image = r.normal(size=(h, w))
    c = fvr.Ctf(12000, 10500, 40)
    signs = np.sign(relion_ctf(np.fft.fftfreq(w, ps)[None, :], np.fft.fftfreq(h, ps)[:, None],
                               (12000, 10500, 40, 300, 2.7, 0.1)))
    signs[signs == 0] = 1
    expected = np.fft.ifft2(np.fft.fft2(image) * signs).real
    flipped = fvr.phase_flip(image, c, pixel_spacing=ps)
    assert np.max(np.abs(flipped - expected)) < 1e-12 * np.max(np.abs(image)) * w * h
    assert np.max(np.abs(fvr.phase_flip(flipped, c, pixel_spacing=ps) - image)) < 1e-12 * w * h
    assert flipped.dtype == np.float64 and image.shape == flipped.shape


def setting(count, r):
    n = 24
    blobs = Blobs((n, n, n), (1, 1, 1), (0, 0, 0), count=3, seed=int(r.integers(1 << 30)))
    like = {"size": (n, n, n), "spacing": (1, 1, 1), "origin": (0, 0, 0)}
    views = fvr.random_views(like, count, size=(n + 10, n + 10), seed=int(r.integers(1 << 30)))
    ctfs = [fvr.Ctf(float(du), float(du) * 0.95, float(r.uniform(-90, 90)), cs=0.5,
                    phase_flipped=bool(r.uniform() < 0.3))
            for du in r.uniform(800, 2500, count)]
    return blobs, views, ctfs, {"grid": (n, n, n), "spacing": (1, 1, 1)}


def test_projector_through_ctfs_has_its_exact_adjoint():
    r = rng()
    _, views, ctfs, grid = setting(6, r)
    A = fvr.Projector(views, **grid, ctfs=ctfs, precision="double")
    x = r.normal(size=A.volume_shape)
    y = r.normal(size=A.stack_shape)
    ax, aty = A.forward(x), A.adjoint(y)
    lhs, rhs = float(np.sum(ax * y)), float(np.sum(x * aty))
    assert abs(lhs - rhs) <= 1e-12 * math.sqrt(np.sum(ax * ax) * np.sum(y * y))
    plain = fvr.Projector(views, **grid, precision="double").forward(x)
    assert np.max(np.abs(plain - ax)) > 0.1 * np.max(np.abs(plain))  # the CTFs act
    back = fvr.backproject(y, views, **grid, ctfs=ctfs, precision="double")
    assert np.max(np.abs(back - aty)) <= 1e-5 * np.max(np.abs(aty))


def test_reconstruct_through_ctfs():
    r = rng()
    blobs, views, ctfs, grid = setting(150, r)
    truth = blobs.volume().astype(np.float64)
    images = fvr.Projector(views, **grid, ctfs=ctfs).forward(truth)

    def error(v):
        return float(np.linalg.norm(v - truth) / np.linalg.norm(truth))

    wiener, report = fvr.reconstruct(images, views, **grid, ctfs=ctfs, method="fourier",
                                     report=True)
    ignored = fvr.reconstruct(images, views, **grid, method="fourier")
    cg = fvr.reconstruct(images, views, **grid, ctfs=ctfs, iterations=5)
    print(f"fourier through the CTFs {error(wiener):.3g}, ignoring them {error(ignored):.3g}, "
          f"cg(5) {error(cg):.3g}")
    assert error(wiener) < 0.25 * error(ignored)
    assert error(cg) < error(wiener)
    assert len(report["fsc"]) > 3 and report["fsc"][1] > 0.99 and report["fsc_step"] > 0
    stated = fvr.reconstruct(images, views, **grid, ctfs=ctfs, method="fourier", wiener_snr=1e6)
    assert error(stated) < 0.25 * error(ignored)
    with pytest.raises(ValueError, match="wiener_snr"):
        fvr.reconstruct(images, views, **grid, ctfs=ctfs, wiener_snr=1.0)
    with pytest.raises(ValueError, match="CTFs for"):
        fvr.reconstruct(images, views, **grid, ctfs=ctfs[:-1], method="fourier")
    with pytest.raises(ValueError, match="fvr.Ctf"):
        fvr.Projector(views, **grid, ctfs=[1.0] * len(views))
