"""fvr.backproject against fvr backproject, and fvr.reconstruct of a known blob volume."""

import numpy as np

import fvr
from conftest import Blobs, rel_max


def rel_l2(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_backproject_equals_cli(tmp_path, cli):
    rng = np.random.default_rng(4)
    grid, spacing, origin = (14, 12, 10), (1.0, 1.2, 0.9), (-3.0, 2.0, 1.0)
    centre = np.array(origin) + (np.array(grid) - 1) * np.array(spacing) / 2
    views = [fvr.View(view_dir=d, up=(0, 0, 1), size=(18, 16), pixel_spacing=0.8, center=centre)
             for d in ((0, 1, 0), (1, 1, -0.3), (-0.5, 0.2, 0.4))]
    images = rng.uniform(0, 1, (3, 16, 18)).astype(np.float32)
    stack = tmp_path / "stack.nrrd"
    fvr.write_volume(str(stack), images.copy(), spacing=(0.8, 0.8, 1))
    geometry = tmp_path / "views.json"
    fvr.write_views(views, str(geometry))
    out = tmp_path / "bp.nrrd"
    cli("backproject", stack, "--geometry", geometry, "--grid", "14,12,10", "--spacing",
        "1,1.2,0.9", "--origin", "-3,2,1", "-o", out, "-q")
    cli_volume, g = fvr.read_volume(str(out))
    volume = fvr.backproject(images, views, grid=grid, spacing=spacing, origin=origin)
    assert volume.shape == (10, 12, 14) and volume.dtype == np.float32
    assert g["size"] == grid
    assert rel_max(volume, cli_volume) <= 1e-6
    # float64 images take the double path of the same adjoint
    assert rel_max(fvr.backproject(images.astype(np.float64), views, grid=grid,
                                   spacing=spacing, origin=origin), cli_volume) <= 1e-5


def test_backproject_is_the_projectors_adjoint():
    rng = np.random.default_rng(8)
    s = fvr.Spectrum(np.zeros((10, 11, 12), np.float32), spacing=(1, 1, 1.2), tolerance=0)
    views = [s.view(azimuth=a, elevation=10, size=(14, 12)) for a in (0, 50, 110)]
    y = rng.uniform(-1, 1, (3, 12, 14))
    A = fvr.Projector(views, like=s, precision="double")
    assert rel_max(fvr.backproject(y, views, like=s, precision="double"), A.adjoint(y)) <= 1e-6


def test_reconstruct_blobs():
    grid, spacing = (24, 24, 24), (1.0, 1.0, 1.0)
    blobs = Blobs(grid, spacing, (0, 0, 0), count=3, seed=5)
    truth = blobs.volume()
    s = fvr.Spectrum(truth, spacing=spacing, tolerance=1e-5)
    rng = np.random.default_rng(9)
    views = []
    for _ in range(40):
        d = rng.normal(size=3)
        up = rng.normal(size=3)
        views.append(s.view(view_dir=d, up=up, size=(32, 32)))
    # images from the closed form, independent of the renderer
    images = np.stack([blobs.projection(v) for v in views]).astype(np.float32)
    fourier = fvr.reconstruct(images, views, like=s, method="fourier")
    assert fourier.shape == truth.shape
    assert rel_l2(fourier, truth) <= 0.15
    cg, report = fvr.reconstruct(images, views, like=s, method="cg", iterations=8, report=True)
    assert report["iterations"] == 8 and len(report["residuals"]) == 8
    assert all(b <= a * (1 + 1e-9) for a, b in zip(report["residuals"], report["residuals"][1:]))
    assert rel_l2(cg, truth) <= 0.02
    assert rel_l2(cg, truth) < rel_l2(fourier, truth)
    assert report["preconditioned"] is True
    # plain CGLS: the same problem, further from its solution after as many iterations
    plain, report = fvr.reconstruct(images, views, like=s, method="cg", iterations=8,
                                    precondition=False, report=True)
    assert report["preconditioned"] is False
    assert rel_l2(cg, truth) < 0.75 * rel_l2(plain, truth)  # 4.9e-3 against 8.2e-3


def test_reconstruct_tilt_series_plane_by_plane():
    grid, spacing = (24, 24, 24), (1.0, 1.0, 1.0)
    blobs = Blobs(grid, spacing, (0, 0, 0), count=3, seed=6)
    truth = blobs.volume()
    s = fvr.Spectrum(truth, spacing=spacing, tolerance=1e-5)
    views = [s.view(azimuth=180 * i / 60, size=(36, 24)) for i in range(60)]
    images = np.stack([blobs.projection(v) for v in views]).astype(np.float32)
    planes, report = fvr.reconstruct(images, views, like=s, method="fourier", report=True)
    assert report["tilt_axis"] == 2
    volume, report = fvr.reconstruct(images, views, like=s, method="fourier", gridding="3d",
                                     report=True)
    assert report["tilt_axis"] is None
    assert rel_l2(planes, truth) <= 5e-3
    assert rel_l2(volume, truth) <= 1e-2
    try:
        fvr.reconstruct(images, views, like=s, method="fourier", gridding="2d")
        raise AssertionError("gridding='2d' accepted")
    except ValueError as e:
        assert "gridding" in str(e)
