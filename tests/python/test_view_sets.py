"""fvr.orbit_views and fvr.random_views: the geometry of the sets (angles between views, the
tilt axis as up, uniform directions) checked against its definition, and the command line's
--orbit/--tilt-axis/--random-views views equal to the module's."""

import json
import math
import os

import numpy as np
import pytest

import fvr

GRID = {"size": (30, 24, 20), "spacing": (1.0, 1.2, 0.9), "origin": (-3.0, 2.0, 1.0)}


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def angle_deg(a, b):
    """The angle between two directions, well conditioned at 0 and 180 degrees (acos of their
    dot product is not: its rounding alone reads 1e-6 degrees between equal vectors)."""
    a, b = unit(a), unit(b)
    return math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(np.dot(a, b))))


def test_random_geometry_of_orbits():
    seed = int(os.environ.get("FVR_VIEWSETS_SEED", "4242"))
    cases = int(os.environ.get("FVR_VIEWSETS_CASES", "12"))
    rng = np.random.default_rng(seed)
    for case in range(cases):
        count = int(rng.integers(2, 24))
        arc = float(rng.choice([360.0, rng.uniform(-300, 300)]))
        if abs(arc) < 1:
            arc = 90.0
        axis = rng.normal(size=3)
        first = rng.normal(size=3)
        views = fvr.orbit_views(GRID, count, arc=arc, tilt_axis=tuple(axis), view_dir=tuple(first))
        assert len(views) == count, (seed, case)
        up = unit(axis)
        sizes = {v.size for v in views}
        assert len(sizes) == 1, (seed, case)  # one size holds the volume in every view
        for i, v in enumerate(views):
            assert np.allclose(v.up, up, atol=1e-12), (seed, case, i)
            assert abs(np.dot(v.view_dir, up)) < 1e-12, (seed, case, i)
            # the step between views, and the first view's direction: the request's made
            # perpendicular to the axis
            step = abs(arc) / count * i
            expected = step if step <= 180 else 360 - step
            assert abs(angle_deg(views[0].view_dir, v.view_dir) - expected) < 1e-7, (seed, case, i)
        d0 = unit(first) - np.dot(unit(first), up) * up
        assert np.allclose(views[0].view_dir, unit(d0), atol=1e-12), (seed, case)


def test_random_views_are_uniform_and_seeded():
    views = fvr.random_views(GRID, 3000, seed=11)
    d = np.array([v.view_dir for v in views])
    u = np.array([v.up for v in views])
    assert np.allclose(np.linalg.norm(d, axis=1), 1, atol=1e-12)
    assert np.max(np.abs(np.sum(d * u, axis=1))) < 1e-12
    # uniform on the sphere: each coordinate has mean 0 and variance 1/3 (sd of the mean 0.0105)
    assert np.max(np.abs(d.mean(axis=0))) < 0.045
    assert np.max(np.abs((d ** 2).mean(axis=0) - 1 / 3)) < 0.03
    assert len({v.size for v in views}) == 1
    again = fvr.random_views(GRID, 3000, seed=11)
    assert all(a.view_dir == b.view_dir and a.up == b.up for a, b in zip(views, again))
    other = fvr.random_views(GRID, 5, seed=12)
    assert other[0].view_dir != views[0].view_dir
    sized = fvr.random_views(GRID, 4, seed=3, size=(17, 9), pixel_spacing=0.5)
    assert all(v.size == (17, 9) and v.pixel_spacing == 0.5 for v in sized)


def test_equal_to_the_command_line(tmp_path, cli):
    vol = np.random.default_rng(2).uniform(0, 1, (20, 24, 30)).astype(np.float32)
    path = tmp_path / "v.nrrd"
    fvr.write_volume(str(path), vol, spacing=GRID["spacing"], origin=GRID["origin"])
    for flags, views in [
        (["--random-views", 7, "--seed", 5], fvr.random_views(GRID, 7, seed=5)),
        (["--orbit", 9, "--arc", 120, "--tilt-axis", "1,2,0.5", "--view-dir", "0,1,1"],
         fvr.orbit_views(GRID, 9, arc=120, tilt_axis=(1, 2, 0.5), view_dir=(0, 1, 1))),
    ]:
        geometry = tmp_path / "views.json"
        if geometry.exists():
            geometry.unlink()
        cli("render", path, *flags, "--geometry", geometry, "--stack", tmp_path / "s.nrrd", "-q")
        from_cli = fvr.read_views(str(geometry))
        assert len(from_cli) == len(views)
        for a, b in zip(from_cli, views):
            assert np.allclose(a.view_dir, b.view_dir, atol=1e-12)
            assert np.allclose(a.up, b.up, atol=1e-12)
            assert np.allclose(a.center, b.center, atol=1e-9)
            assert a.size == b.size


def test_errors_name_the_keyword():
    with pytest.raises(ValueError, match="tilt_axis: the axis is the zero vector"):
        fvr.orbit_views(GRID, 4, tilt_axis=(0, 0, 0))
    with pytest.raises(ValueError, match="count: must be 1"):
        fvr.random_views(GRID, 0)
    with pytest.raises(ValueError, match="like= gives the volume's grid"):
        fvr.orbit_views(None, 4)
    with pytest.raises(ValueError, match="arc: degrees"):
        fvr.orbit_views(GRID, 4, arc=float("nan"))
    with pytest.raises(ValueError, match="oversampling: the padding factor must be at least 1"):
        fvr.Spectrum(np.zeros((4, 4, 4), np.float32), oversampling=0.5)
