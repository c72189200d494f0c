"""Spectrum.project and Spectrum.view take the view direction and up positionally, as
project(view_dir, up, size=..., ...), or an fvr.View / view dict, or keyword arguments."""

import numpy as np

import fvr
from conftest import rel_max


def test_positional_view_dir_and_up():
    rng = np.random.default_rng(5)
    vol = rng.uniform(0, 1, (10, 11, 12)).astype(np.float32)  # [z, y, x]
    s = fvr.Spectrum(vol, threads=1)
    # Rays along +x, up +z: right = x cross z = -y, so columns run along -y and rows along -z;
    # pixel centres on voxel centres make the image the exact voxel sums along x.
    truth = vol.astype(np.float64).sum(axis=2)[::-1, ::-1]
    kwargs = dict(size=(11, 10), pixel_spacing=1)
    positional = s.project((1, 0, 0), (0, 0, 1), **kwargs)
    assert positional.shape == (10, 11)
    assert rel_max(positional, truth) <= 1e-4
    assert np.array_equal(positional, s.project(view_dir=(1, 0, 0), up=(0, 0, 1), **kwargs))
    assert np.array_equal(positional, s.project(np.array([1.0, 0, 0]), up=(0, 0, 1), **kwargs))
    assert np.array_equal(positional, s.project([1, 0, 0], **kwargs))  # up defaults to +z
    view = s.view((1, 0, 0), (0, 0, 1), **kwargs)
    assert view.view_dir == (1, 0, 0) and view.up == (0, 0, 1) and view.right == (0, -1, 0)
    assert np.array_equal(positional, s.project(view))
    assert np.array_equal(positional, s.project(view.to_dict()))
    assert np.array_equal(positional, s.project([view]))  # a list of one view
    oblique = s.view((1, 1, -0.3), (0, 0, 1), size=(16, 16))
    assert oblique.size == (16, 16)
    assert np.allclose(oblique.view_dir, np.array([1, 1, -0.3]) / np.linalg.norm([1, 1, -0.3]))
