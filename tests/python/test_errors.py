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
    with pytest.raises(ValueError, match="precondition are for 'cg'"):
        fvr.reconstruct(np.zeros((2, 6, 8), np.float32), views, like=spectrum, method="fourier",
                        precondition=False)
    with pytest.raises(ValueError, match="iterations"):
        fvr.reconstruct(np.zeros((2, 6, 8), np.float32), views, like=spectrum, iterations=0)
    A = fvr.Projector(views, like=spectrum)
    with pytest.raises(ValueError, match="expected"):
        A.forward(np.zeros((12, 12, 11)))
    with pytest.raises(ValueError, match="C-contiguous"):
        A.adjoint(np.zeros((2, 6, 16))[:, :, ::2])


@pytest.mark.parametrize("degrees", [np.nan, np.inf, -np.inf])
def test_orbit_not_finite(spectrum, degrees):
    with pytest.raises(ValueError, match="orbit: degrees must be finite"):
        spectrum.view().orbit(degrees)


def test_views_checked_where_accepted(spectrum):
    good = spectrum.view(size=(8, 8))
    with pytest.raises(ValueError, match="view_dir: not finite"):
        fvr.View(view_dir=(np.nan, 1, 0), center=(0, 0, 0), size=(8, 8), pixel_spacing=1)
    with pytest.raises(ValueError, match="center: not finite"):
        spectrum.project({"center": (0, np.inf, 0)})
    with pytest.raises(ValueError, match="pixel_spacing"):
        spectrum.project_many([good, {"pixel_spacing": np.nan}])
    views = [good, spectrum.view(azimuth=90, size=(8, 8))]
    with pytest.raises(ValueError, match="not finite"):
        fvr.backproject(np.zeros((2, 8, 8), np.float32), [views[0], {"up": (0, np.nan, 1)}],
                        like=spectrum)
    with pytest.raises(ValueError, match="not finite"):
        fvr.Projector([{"view_dir": (np.inf, 0, 0)}], like=spectrum)


@pytest.mark.parametrize("call, words", [
    (lambda s, i, v: fvr.Spectrum(good_volume(), tolerance=0, kernel=3), "kernel: expected"),
    (lambda s, i, v: fvr.Spectrum(good_volume(), tolerance=0, precision=3), "precision: expected"),
    (lambda s, i, v: fvr.backproject(i, v, like=s, kernel=3), "kernel: expected"),
    (lambda s, i, v: fvr.backproject(i, v, like=s, precision=3), "precision: expected"),
    (lambda s, i, v: fvr.reconstruct(i, v, like=s, iterations="3"), "iterations: expected"),
    (lambda s, i, v: fvr.reconstruct(i, v, like=s, iterations=3.5), "iterations: expected"),
    (lambda s, i, v: fvr.reconstruct(i, v, like=s, iterations=10**12), "iterations: must be"),
    (lambda s, i, v: fvr.reconstruct(i, v, like=s, iterations=10**30), "iterations: expected"),
    (lambda s, i, v: fvr.reconstruct(i, v, like=s, tikhonov="a"), "tikhonov: expected"),
    (lambda s, i, v: fvr.reconstruct(i, v, like=s, precision=3), "precision: expected"),
    (lambda s, i, v: fvr.Projector(v, like=s, kernel=3), "kernel: expected"),
    (lambda s, i, v: fvr.Projector(v, like=s, precision=1.5), "precision: expected"),
])
def test_wrong_typed_keywords(spectrum, call, words):
    views = [spectrum.view(size=(8, 6)), spectrum.view(azimuth=90, size=(8, 6))]
    with pytest.raises(ValueError, match=words):
        call(spectrum, np.zeros((2, 6, 8), np.float32), views)


def huge_views(count):
    # count views of 100000 x 100000 pixels: 40 GB each, more than a terabyte for 30
    v = fvr.View(view_dir=(1, 0, 0), center=(0, 0, 0), size=(100000, 100000), pixel_spacing=1)
    return [v] * count


def test_memory_checked_before_allocating(spectrum):
    with pytest.raises(RuntimeError, match="project_many: the .* stack needs"):
        spectrum.project_many(huge_views(30))
    with pytest.raises(RuntimeError, match="Projector.*needs"):
        fvr.Projector(huge_views(30), like=spectrum)
    small = fvr.View(view_dir=(1, 0, 0), center=(0, 0, 0), size=(4, 4), pixel_spacing=1)
    with pytest.raises(RuntimeError, match="Projector.*needs"):
        fvr.Projector([small], grid=(100000,) * 3)
    with pytest.raises(RuntimeError, match="phantom: a 100000\\^3 volume needs"):
        fvr.phantom("blobs", 100000)


def test_one_view_for_project(spectrum):
    with pytest.raises(ValueError, match="project renders one view .got 2.; use project_many"):
        spectrum.project([spectrum.view(), spectrum.view(azimuth=90)])
    two = {"pixel_spacing": 1, "size": [8, 8],
           "views": [{"view_dir": [1, 0, 0], "up": [0, 0, 1]},
                     {"view_dir": [0, 1, 0], "up": [0, 0, 1]}]}
    with pytest.raises(ValueError, match="use project_many"):
        spectrum.project(two)
    with pytest.raises(ValueError, match="given twice"):
        spectrum.project((1, 0, 0), view_dir=(1, 0, 0))
    with pytest.raises(ValueError, match="view_dir: expected three numbers"):
        spectrum.project((1, 0))
    with pytest.raises(ValueError, match="not both"):
        spectrum.project(spectrum.view(), (0, 0, 1))


def test_masked_arrays_rejected(spectrum):
    vol = np.ma.masked_array(good_volume(), mask=good_volume() > 0)
    with pytest.raises(ValueError, match="masked array"):
        fvr.Spectrum(vol)
    views = [spectrum.view(size=(8, 6))]
    with pytest.raises(ValueError, match="masked array"):
        fvr.backproject(np.ma.masked_array(np.zeros((1, 6, 8), np.float32)), views, like=spectrum)
