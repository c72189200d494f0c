"""Bad input raises ValueError (usage) or RuntimeError (everything else), never a crash."""

import numpy as np
import pytest

import fvr


@pytest.fixture(scope="module")
def spectrum():
    vol = np.zeros((12, 12, 12), dtype=np.float32)
    vol[6, 6, 6] = 1
    return fvr.Spectrum(vol, threads=1)


def good_volume():
    return np.ones((8, 9, 10), dtype=np.float32)


@pytest.mark.parametrize("volume, words", [
    (np.ones((8, 9, 10), dtype=np.int32), "dtype"),
    (np.ones((8, 9, 10), dtype=np.float16), "dtype"),
    (np.ones((8, 9), dtype=np.float32), "3-D"),
    (np.ones((2, 8, 9, 10), dtype=np.float32), "3-D"),
    (np.ones((8, 9, 20), dtype=np.float32)[:, :, ::2], "C-contiguous"),
    (np.asfortranarray(np.ones((8, 9, 10), dtype=np.float32)), "C-contiguous"),
    (np.ones((8, 0, 10), dtype=np.float32), "length 0"),
    (np.array([[[np.nan, 1.0], [np.inf, 2.0]]] * 3), "6 NaN or infinite"),
])
def test_bad_volume(volume, words):
    with pytest.raises(ValueError, match=words):
        fvr.Spectrum(volume)


@pytest.mark.parametrize("kwargs, words", [
    (dict(spacing=(1, 0, 1)), "spacing"),
    (dict(spacing=(1, 1)), "three numbers"),
    (dict(origin=(0, np.nan, 0)), "origin"),
    (dict(direction=[[1, 0], [0, 1]]), "3 x 3"),
    (dict(direction=np.zeros((3, 3))), "direction"),
    (dict(threads=-1), "threads"),
    (dict(tolerance=-1), "tolerance"),
    (dict(tolerance=0, kernel="bicubic"), "bicubic"),
    (dict(kernel="trilinear"), "tolerance"),  # the default tolerance chooses the kernel
    (dict(tolerance=0, precision="half"), "precision"),
    (dict(oversampling=0.5), "oversampling"),
])
def test_bad_spectrum_arguments(kwargs, words):
    with pytest.raises(ValueError, match=words):
        fvr.Spectrum(good_volume(), **kwargs)


@pytest.mark.parametrize("kwargs", [
    dict(view_dir=(0, 0, 0)),
    dict(view_dir=(0, 1, 0), up=(0, 2, 0)),
    dict(view_dir=(np.nan, 1, 0)),
    dict(size=(0, 10)),
    dict(size=(10,)),
    dict(pixel_spacing=0),
    dict(pixel_spacing=-1),
    dict(azimuth=np.inf),
    dict(pixel_spacing="1"),
    dict(center=(0, 0)),
])
def test_bad_views(spectrum, kwargs):
    with pytest.raises(ValueError):
        spectrum.project(**kwargs)


def test_bad_view_lists(spectrum):
    with pytest.raises(ValueError, match="unknown key"):
        spectrum.project_many([{"view_dir": (1, 0, 0), "colour": 1}])
    with pytest.raises(ValueError, match="azimuth"):
        spectrum.project_many([{"azimuth": "north"}])
    with pytest.raises(ValueError, match="fvr.View or a dict"):
        spectrum.project_many([3])
    with pytest.raises(ValueError, match="no views"):
        spectrum.project_many([])
    with pytest.raises(ValueError, match="same size"):
        spectrum.project_many([spectrum.view(size=(8, 8)), spectrum.view(size=(9, 8))])
    with pytest.raises(ValueError):
        spectrum.project_many({"pixel_spacing": 1, "size": [8, 8], "views": []})
    with pytest.raises(ValueError):
        fvr.views_from_json('{"pixel_spacing": 1, "size": [8, 8], '
                            '"views": [{"view_dir": [0, 0, 0], "up": [0, 0, 1]}]}')
    with pytest.raises(ValueError, match="center"):
        fvr.View(view_dir=(1, 0, 0), size=(8, 8), pixel_spacing=1)  # no volume to centre on
    with pytest.raises(ValueError, match="not both"):
        spectrum.project(spectrum.view(), azimuth=3)


def test_files():
    with pytest.raises(RuntimeError, match="no-such-file"):
        fvr.read_volume("no-such-file.nrrd")
    with pytest.raises(RuntimeError):
        fvr.read_views("no-such-views.json")


def test_bad_tomography_input(spectrum):
    views = [spectrum.view(size=(8, 6)), spectrum.view(azimuth=90, size=(8, 6))]
    with pytest.raises(ValueError, match="shape"):
        fvr.backproject(np.zeros((3, 6, 8), np.float32), views, like=spectrum)
    with pytest.raises(ValueError, match="dtype"):
        fvr.backproject(np.zeros((2, 6, 8), np.int64), views, like=spectrum)
    bad = np.zeros((2, 6, 8), np.float32)
    bad[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match="1 NaN"):
        fvr.backproject(bad, views, like=spectrum)
    with pytest.raises(ValueError, match="grid"):
        fvr.backproject(np.zeros((2, 6, 8), np.float32), views)
    with pytest.raises(ValueError, match="like="):
        fvr.backproject(np.zeros((2, 6, 8), np.float32), views, like=spectrum, grid=(4, 4, 4))
    with pytest.raises(ValueError, match="method"):
        fvr.reconstruct(np.zeros((2, 6, 8), np.float32), views, like=spectrum, method="art")
    with pytest.raises(ValueError, match="one pass"):
        fvr.reconstruct(np.zeros((2, 6, 8), np.float32), views, like=spectrum, method="fourier",
                        iterations=3)
    with pytest.raises(ValueError, match="iterations"):
        fvr.reconstruct(np.zeros((2, 6, 8), np.float32), views, like=spectrum, iterations=0)
    A = fvr.Projector(views, like=spectrum)
    with pytest.raises(ValueError, match="expected"):
        A.forward(np.zeros((12, 12, 11)))
    with pytest.raises(ValueError, match="C-contiguous"):
        A.adjoint(np.zeros((2, 6, 16))[:, :, ::2])
