"""The module's images equal the command line's (same volume, views and settings) and the
closed-form projections of the blobs."""

import numpy as np

import fvr
from conftest import Blobs, rel_max

SPACING = (1.0, 1.3, 0.8)
ORIGIN = (-5.0, 3.0, 2.0)


def blob_setup(tmp_path):
    blobs = Blobs((34, 28, 44), SPACING, ORIGIN, count=3, seed=7)
    vol = blobs.volume()
    path = tmp_path / "blobs.nrrd"
    fvr.write_volume(str(path), vol, spacing=SPACING, origin=ORIGIN)
    return blobs, vol, path


def test_views_equal_cli_stack(tmp_path, cli):
    blobs, vol, path = blob_setup(tmp_path)
    s = fvr.Spectrum(vol, spacing=SPACING, origin=ORIGIN, tolerance=1e-4, threads=2)
    views = [
        s.view(size=(40, 36), pixel_spacing=0.9),
        s.view(view_dir=(1, 1, -0.3), up=(0, 0, 1), size=(40, 36), pixel_spacing=0.9),
        s.view(view_dir=(-0.4, 0.2, 1), up=(0, 1, 0), size=(40, 36), pixel_spacing=0.9,
               center=(10, 20, 20)),
        s.view(azimuth=35, elevation=20, roll=10, size=(40, 36), pixel_spacing=0.9),
    ]
    geometry = tmp_path / "views.json"
    fvr.write_views(views, str(geometry))
    stack_path = tmp_path / "stack.nrrd"
    cli("render", path, "--geometry", geometry, "--stack", stack_path, "--tolerance", "1e-4",
        "--threads", 2, "-q")
    cli_stack, g = fvr.read_volume(str(stack_path))
    assert cli_stack.shape == (4, 36, 40)
    assert g["spacing"][0] == 0.9

    many = s.project_many(views)
    assert many.shape == (4, 36, 40) and many.dtype == np.float32
    for i, v in enumerate(views):
        one = s.project(v)
        assert one.shape == (36, 40)
        assert rel_max(one, cli_stack[i]) <= 1e-6, i
        assert rel_max(many[i], cli_stack[i]) <= 1e-6, i
        # and both against the closed form of the band-limited blobs
        assert rel_max(one, blobs.projection(v)) <= 1e-4, i

    # the views read back from the file are the same views
    again = fvr.read_views(str(geometry))
    assert rel_max(s.project_many(again), cli_stack) <= 1e-6


def test_keyword_view_equals_cli_defaults(tmp_path, cli):
    _, vol, path = blob_setup(tmp_path)
    s = fvr.Spectrum(vol.astype(np.float64), spacing=SPACING, origin=ORIGIN, tolerance=1e-4)
    out = tmp_path / "view.nrrd"
    cli("render", path, "--view-dir", "1,0.5,-0.2", "--up", "0,0,1", "--stack", out,
        "--tolerance", "1e-4", "-q")
    cli_image, _ = fvr.read_volume(str(out))  # a stack of one view
    image = s.project(view_dir=(1, 0.5, -0.2), up=(0, 0, 1))
    assert cli_image.shape == (1,) + image.shape
    assert rel_max(image, cli_image[0]) <= 1e-6


def test_axis_aligned_view_is_the_voxel_sum():
    # docs/conventions.md: pixel centres on voxel centres, pixel spacing the voxel spacing: exact sums
    rng = np.random.default_rng(3)
    vol = rng.uniform(0, 1, (12, 10, 14)).astype(np.float32)  # z, y, x
    s = fvr.Spectrum(vol, spacing=(1.0, 1.5, 1.0), tolerance=1e-5)
    image = s.project(view_dir=(0, 1, 0), up=(0, 0, 1), size=(14, 12), pixel_spacing=1.0)
    # rays along +y sum over y times 1.5; row 0 is the top (largest z), column 0 the smallest x
    truth = vol.astype(np.float64).sum(axis=1)[::-1, :] * 1.5
    assert rel_max(image, truth) <= 2e-5


def test_output_owns_its_buffer():
    vol = Blobs((16, 16, 16), (1, 1, 1), (0, 0, 0), count=1).volume()
    s = fvr.Spectrum(vol, threads=1)
    image = s.project(size=(20, 16))
    assert image.flags["C_CONTIGUOUS"] and image.flags["WRITEABLE"]
    assert image.base is not None  # the C++ image, not a copy of it
    del s
    assert np.isfinite(image).all() and image.max() > 0


def test_rotated_volume_equals_cli(tmp_path, cli):
    # a direction matrix other than the identity (a rotation about z and x), written to the
    # file and given to the Spectrum: the same world geometry both ways
    cz, sz, cx, sx = np.cos(0.4), np.sin(0.4), np.cos(-0.3), np.sin(-0.3)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    direction = rz @ rx
    vol = Blobs((30, 26, 22), SPACING, (0, 0, 0), count=2, seed=3).volume()
    path = tmp_path / "rotated.nrrd"
    fvr.write_volume(str(path), vol, spacing=SPACING, origin=ORIGIN, direction=direction)
    read, g = fvr.read_volume(str(path))
    assert np.array_equal(read, vol)
    assert np.allclose(g["direction"], direction, atol=1e-6)
    s = fvr.Spectrum(vol, spacing=SPACING, origin=ORIGIN, direction=direction.flatten())
    views = [s.view(size=(32, 30)), s.view(view_dir=(0.3, -1, 0.5), size=(32, 30))]
    geometry = tmp_path / "views.json"
    fvr.write_views(views, str(geometry))
    stack_path = tmp_path / "stack.nrrd"
    cli("render", path, "--geometry", geometry, "--stack", stack_path, "--tolerance", "1e-4",
        "-q")
    cli_stack, _ = fvr.read_volume(str(stack_path))
    assert rel_max(s.project_many(views), cli_stack) <= 1e-6
