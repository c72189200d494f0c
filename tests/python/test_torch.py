"""fvr.torch: projection as a PyTorch autograd function. gradcheck in double for the volume
and the images, the volume gradient equal to fvr.backproject, float32 against float64,
SpectrumModule's two paths, and the errors. Skipped where torch (python3-torch) is missing.
FVR_PY_SEED."""

import os

import numpy as np
import pytest

import fvr

torch = pytest.importorskip("torch")
import fvr.torch as ft  # noqa: E402


def setting(n=8, views=3, size=10):
    r = np.random.default_rng(int(os.environ.get("FVR_PY_SEED", "36")))
    like = {"size": (n, n, n), "spacing": (1, 1, 1), "origin": (0, 0, 0)}
    vs = fvr.random_views(like, views, size=(size, size), seed=int(r.integers(1 << 30)))
    return r, vs, {"grid": (n, n, n), "spacing": (1, 1, 1), "origin": (0, 0, 0)}


def test_gradcheck_volume_and_images():
    r, views, grid = setting()
    p = ft.Projection(views, **grid, precision="double")
    x = torch.tensor(r.normal(size=(8, 8, 8)), dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda v: ft.project(v, p), (x,))
    y = torch.tensor(r.normal(size=(3, 10, 10)), dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda s: ft.backproject(s, p), (y,))


def test_gradcheck_shifts():
    # (a small volume: gradcheck projects once per value it perturbs)
    r, views, grid = setting(n=5, views=2, size=8)
    keywords = dict(grid, precision="double")
    x = torch.tensor(r.normal(size=(5, 5, 5)), dtype=torch.float64, requires_grad=True)
    s = torch.tensor(r.normal(size=(2, 2)) * 0.7, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda v, t: ft.project(v, views, shifts=t, **keywords),
                                    (x, s))


def test_gradcheck_pose():
    # Random volumes of white noise (energy up to Nyquist, so the slice's moving edges count),
    # random views, rotations and shifts, the Gauss rule at the tightest tolerance (2e-7)
    r, views, grid = setting(n=6, views=2, size=9)
    keywords = dict(grid, precision="double", tolerance=2e-7)
    x = torch.tensor(r.normal(size=(6, 6, 6)), dtype=torch.float64, requires_grad=True)
    w = torch.tensor(r.normal(size=(2, 3)) * 0.4, dtype=torch.float64, requires_grad=True)
    s = torch.tensor(r.normal(size=(2, 2)) * 0.7, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(
        lambda v, a, t: ft.project(v, views, rotations=a, shifts=t, **keywords), (x, w, s))
    # Matrices: the derivative is the rotations' (an off-rotation step is projected back)
    m = ft.rotation_matrices(w.detach()).requires_grad_()
    assert torch.autograd.gradcheck(
        lambda q: ft.project(x.detach(), views, rotations=q, **keywords), (m,))


def test_rotation_turns_the_view_about_its_centre():
    # A quarter turn about the view direction turns the image a quarter about its centre:
    # the convention (R applied to the view's axes, about its centre) and its sign
    _, _, grid = setting(n=16)
    x = np.zeros((16, 16, 16))
    z, y, xx = np.mgrid[:16, :16, :16]
    x = np.exp(-((xx - 10.0) ** 2 + (y - 6.0) ** 2 + (z - 8.0) ** 2) / 3.0)
    v = fvr.View(view_dir=(0, 0, 1), up=(0, 1, 0), center=(7.5, 7.5, 7.5), size=(16, 16),
                 pixel_spacing=1.0)
    keywords = dict(grid, precision="double")
    t = torch.tensor(x)
    plain = ft.project(t, [v], **keywords)[0].numpy()
    turned = ft.project(t, [v], rotations=torch.tensor([[0, 0, np.pi / 2]]), **keywords)[0]
    # (right is -x here) R right = -up, R up = right: the image's new x axis runs down the old
    # image and its up along the old x axis, so the content turns a quarter counter-clockwise
    # as displayed, row 0 at the top (np.rot90); within the tolerance, 1e-3 (1.5e-4 measured)
    expected = np.rot90(plain, k=1)
    assert np.max(np.abs(turned.numpy() - expected)) < 1e-3 * np.max(np.abs(plain))
    assert np.max(np.abs(plain - expected)) > 0.1 * np.max(np.abs(plain))


def test_a_shift_moves_the_image_content():
    r, views, grid = setting(n=16, views=2, size=24)
    ps = views[0].pixel_spacing
    x = torch.tensor(fvr.phantom("blobs", 32)[0][8:24, 8:24, 8:24].copy(), dtype=torch.float64)
    plain = ft.project(x, views, **grid, precision="double")
    moved = ft.project(x, views,
                       shifts=torch.tensor([[ps, 0.0], [0.0, 2 * ps]], dtype=torch.float64),
                       **grid, precision="double")
    # Image 0's content one pixel right, image 1's two rows down (a shift of whole pixels), to
    # the tolerance (1e-3; 2e-5 measured): the wrong sign would differ by the image's slope
    peak = plain.abs().max()
    assert torch.max(torch.abs(moved[0, :, 1:] - plain[0, :, :-1])) < 1e-3 * peak
    assert torch.max(torch.abs(moved[1, 2:, :] - plain[1, :-2, :])) < 1e-3 * peak
    assert torch.max(torch.abs(moved[0] - plain[0])) > 1e-2 * peak


def test_volume_gradient_is_the_backprojection():
    r, views, grid = setting(n=12, views=5, size=16)
    x = torch.tensor(r.normal(size=(12, 12, 12)), dtype=torch.float64, requires_grad=True)
    w = r.normal(size=(5, 16, 16))
    (ft.project(x, views, **grid, precision="double") * torch.from_numpy(w)).sum().backward()
    expected = fvr.Projector(views, **grid, precision="double").adjoint(w)
    assert np.array_equal(x.grad.numpy(), expected)
    back = fvr.backproject(w, views, **grid, precision="double")
    # (fvr.backproject returns float32: the same numbers, rounded; 5e-8 measured)
    assert np.max(np.abs(x.grad.numpy() - back)) <= 5e-7 * np.max(np.abs(back))


def test_float32_against_float64():
    r, views, grid = setting(n=12, views=4, size=16)
    v = r.normal(size=(12, 12, 12))
    single = ft.project(torch.tensor(v, dtype=torch.float32), views, **grid)
    double = ft.project(torch.tensor(v, dtype=torch.float64), views, **grid, precision="double")
    assert single.dtype == torch.float32 and double.dtype == torch.float64
    assert single.shape == (4, 16, 16)
    assert torch.max(torch.abs(single.double() - double)) <= 1e-5 * torch.max(torch.abs(double))


def test_spectrum_module_constant_and_differentiable():
    r, views, grid = setting(n=12, views=4, size=16)
    v = torch.tensor(r.normal(size=(12, 12, 12)), dtype=torch.float32)
    constant = ft.SpectrumModule(v)(views)
    learnt = ft.SpectrumModule(v.clone().requires_grad_())(views)
    assert torch.max(torch.abs(constant - learnt)) <= 1e-5 * torch.max(torch.abs(constant))
    learnt.sum().backward()


def test_errors():
    _, views, grid = setting()
    with pytest.raises(ValueError, match="float32 or float64"):
        ft.project(torch.zeros((8, 8, 8), dtype=torch.int32), views, **grid)
    with pytest.raises(ValueError, match="CPU tensor"):
        ft.project(torch.zeros((8, 8, 8), device="meta"), views, **grid)
    with pytest.raises(ValueError, match="3 dimensions"):
        ft.project(torch.zeros((8, 8)), views, **grid)
    with pytest.raises(ValueError, match="no keywords"):
        ft.project(torch.zeros((8, 8, 8)), ft.Projection(views, **grid), tolerance=1e-3)
    with pytest.raises(ValueError, match="shape"):
        ft.project(torch.zeros((9, 8, 8)), views, **grid)
    with pytest.raises(ValueError, match="not a Projection"):
        ft.project(torch.zeros((8, 8, 8)), ft.Projection(views, **grid),
                   shifts=torch.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"shifts: shape \(3, 2\)"):
        ft.project(torch.zeros((8, 8, 8)), views, shifts=torch.zeros((2, 2)), **grid)
    with pytest.raises(ValueError, match=r"rotations: shape"):
        ft.project(torch.zeros((8, 8, 8)), views, rotations=torch.zeros((3, 4)), **grid)
    with pytest.raises(ValueError, match="reflections"):
        ft.project(torch.zeros((8, 8, 8)), views, rotations=-torch.eye(3).expand(3, 3, 3),
                   **grid)
