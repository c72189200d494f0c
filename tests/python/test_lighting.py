"""Depth cueing and shading from Python against the closed-form lit projections of isotropic
blobs (docs/conventions.md: w = 1 - K t / D; shading A f - (1 - A) h l . grad f)."""

import numpy as np
import pytest

import fvr
from conftest import Blobs, rel_max

SPACING = (0.9, 1.1, 1.3)
ORIGIN = (-4.0, 2.0, 7.0)


def lit_truth(blobs, view, k_over_d, light, ambient, h):
    """Per pixel: the Gaussians' moments along the ray (the pixels lie on the image plane)."""
    w, hgt = view.size
    ps = view.pixel_spacing
    c, right, up = (np.array(t) for t in (view.center, view.right, view.up))
    d = np.array(view.view_dir)
    cols = (np.arange(w) - (w - 1) / 2) * ps
    rows = (np.arange(hgt) - (hgt - 1) / 2) * ps
    p = (c[None, None, :] + cols[None, :, None] * right[None, None, :]
         - rows[:, None, None] * up[None, None, :])
    l = np.zeros(3) if light is None else np.array(light) / np.linalg.norm(light)
    a = 1.0 if light is None else ambient
    hb = (1 - a) * h
    out = np.zeros((hgt, w))
    for amp, m, s in blobs.blobs:
        r = p - m
        along = r @ d
        i0 = amp * np.sqrt(2 * np.pi) * s * np.exp(-0.5 * (np.sum(r * r, -1) - along**2) / s**2)
        s0 = -along
        alpha = a + hb * (r @ l) / s**2
        beta = hb * (d @ l) / s**2
        out += i0 * (alpha + (beta - k_over_d * alpha) * s0 - k_over_d * beta * (s0**2 + s**2))
    return out


@pytest.mark.parametrize("depth_cue,shade", [(1.0, None), (0.0, (1.0, -2.0, 0.5, 0.2)),
                                             (0.7, (0.3, 1.0, 1.0))])
def test_lit_projection_matches_closed_form(depth_cue, shade):
    blobs = Blobs((40, 34, 30), SPACING, ORIGIN, count=3, seed=4)
    sp = fvr.Spectrum(blobs.volume(), spacing=SPACING, origin=ORIGIN, tolerance=1e-4)
    view = sp.view((0.4, 1.0, -0.3), (0.1, 0.0, 1.0))
    img = sp.project(view, depth_cue=depth_cue, shade=shade)
    D = 0.5 * np.linalg.norm((np.array(blobs.size) - 1) * blobs.spacing)
    light = None if shade is None else shade[:3]
    ambient = 0.1 if shade is None or len(shade) == 3 else shade[3]
    truth = lit_truth(blobs, view, depth_cue / D, light, ambient, min(SPACING))
    assert rel_max(img, truth) <= 1e-4
    many = sp.project_many([view, view], depth_cue=depth_cue, shade=shade)
    assert np.array_equal(many[1], img)


def test_lit_bad_arguments():
    blobs = Blobs((32, 32, 32), (1, 1, 1), (0, 0, 0), count=1, seed=2)
    sp = fvr.Spectrum(blobs.volume())
    with pytest.raises(ValueError):
        sp.project(depth_cue=1.5)
    with pytest.raises(ValueError):
        sp.project(shade=(0, 0, 0))
    with pytest.raises(ValueError):
        sp.project(shade=(1, 0))
    with pytest.raises(ValueError):
        sp.project(shade=(1, 0, 0, 2))
