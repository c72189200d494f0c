"""fvr for PyTorch: projections of a volume tensor as autograd functions (docs/python.md).

project(volume, views, ...) is A x, the views' line-integral images of a (Z, Y, X) float32 or
float64 CPU tensor, as a (V, H, W) tensor of its dtype; its backward with respect to the
volume is the exact adjoint A^T on the same nodes and settings (fvr.Projector). backproject
is A^T with A as its backward. SpectrumModule keeps the spectrum of a constant volume and
projects views from it. Imported only where torch is installed (Debian's python3-torch).

project(volume, views, rotations=..., shifts=...) turns each view about its centre and moves its
image's content in its plane, and differentiates with respect to both: from the spectrum's
gradient at the Gauss rule's nodes, gathered in the same pass as the values, and for rotations
the motion of the slice's edges on the volume's Nyquist faces (fvr.PoseProjection); nothing is
differenced.

Not differentiable: the depth-cue and shading parameters; no GPU path (a CUDA tensor raises
ValueError).
"""

import torch

from . import _fvr

__all__ = ["project", "backproject", "rotation_matrices", "Projection", "SpectrumModule"]

import numpy as np


def _check(tensor, what, dims):
    if not isinstance(tensor, torch.Tensor):
        raise ValueError(f"{what}: a torch.Tensor, not {type(tensor).__name__}")
    if tensor.device.type != "cpu":
        raise ValueError(f"{what}: a CPU tensor (fvr has no GPU path), not one on "
                         f"{tensor.device}")
    if tensor.dtype not in (torch.float32, torch.float64):
        raise ValueError(f"{what}: float32 or float64, not {tensor.dtype}")
    if tensor.dim() != dims:
        raise ValueError(f"{what}: {dims} dimensions, not {tensor.dim()}")


def _numpy(tensor):
    return tensor.detach().contiguous().numpy()


class Projection:
    """A fixed list of views and settings: A and A^T (one fvr.Projector), shared by the
    autograd functions of many calls. views and keywords as for fvr.Projector (grid from
    like= or grid=/spacing=/origin=/direction=; tolerance, kernel, precision, threads, ctfs).
    """

    def __init__(self, views, **keywords):
        self.projector = _fvr.Projector(views, **keywords)

    def forward(self, volume):
        return torch.from_numpy(self.projector.forward(_numpy(volume)))

    def adjoint(self, stack):
        return torch.from_numpy(self.projector.adjoint(_numpy(stack)))


class _Linear(torch.autograd.Function):
    """A x (transpose False) or A^T x (True), its backward the other one."""

    @staticmethod
    def forward(ctx, x, projection, transpose):
        ctx.projection, ctx.transpose = projection, transpose
        apply = projection.adjoint if transpose else projection.forward
        return apply(x).to(x.dtype)

    @staticmethod
    def backward(ctx, grad):
        p = ctx.projection
        return (p.forward if ctx.transpose else p.adjoint)(grad).to(grad.dtype), None, None


def _views(views):
    out = []
    for v in views:
        out.append(v if isinstance(v, _fvr.View) else _fvr.View(**v))
    return out


def _orthonormal(matrices):
    """The rotations nearest to (V, 3, 3) matrices (their polar factors): a step of an optimiser
    leaves a matrix slightly off the rotations, and the derivative is the rotations'."""
    u, _, vt = np.linalg.svd(matrices)
    q = u @ vt
    if np.any(np.linalg.det(q) < 0):
        raise ValueError("rotations: matrices with a negative determinant are reflections")
    return q


def _posed(views, rotations, shifts):
    """Each view turned by its rotation about its centre (its axes R right, R up, R view_dir)
    and its image's content moved by its shift: along the image's x axis and down its rows, in
    world units (moving the content by s moves the view's centre by -s)."""
    out = []
    for v, q, (sx, sy) in zip(views, rotations, shifts):
        c, right, up = (np.array(t) for t in (v.center, v.right, v.up))
        right, up = q @ right, q @ up
        out.append({"view_dir": tuple(q @ np.array(v.view_dir)), "up": tuple(up),
                    "size": v.size, "pixel_spacing": v.pixel_spacing,
                    "center": tuple(c - sx * right + sy * up)})
    return out


_GRID = ("like", "grid", "spacing", "origin", "direction")


def _spectrum(volume, keywords):
    """The spectrum of a volume tensor with a Projector's keywords (its grid and settings)."""
    geometry = {}
    like = keywords.get("like")
    if like is not None:
        g = like.geometry if isinstance(like, _fvr.Spectrum) else like
        geometry = {k: g[k] for k in ("spacing", "origin", "direction") if k in g}
    for k in ("spacing", "origin", "direction"):
        if keywords.get(k) is not None:
            geometry[k] = keywords[k]
    settings = {k: v for k, v in keywords.items() if k not in _GRID and k != "ctfs"}
    # (fvr.Projector's default tolerance, not fvr.Spectrum's: the backward's A^T is its)
    settings.setdefault("tolerance", 0.0)
    return _fvr.Spectrum(_numpy(volume), **geometry, **settings)


class _ProjectPose(torch.autograd.Function):
    @staticmethod
    def forward(ctx, volume, rotations, shifts, views, keywords, spectrum):
        q = _orthonormal(_numpy(rotations).astype(float))
        moved = _posed(views, q, _numpy(shifts).astype(float))
        if spectrum is None:
            spectrum = _spectrum(volume, keywords)
        pose = _fvr.PoseProjection(spectrum, moved, pivots=[v.center for v in views],
                                   ctfs=keywords.get("ctfs"))
        ctx.pose, ctx.q, ctx.moved, ctx.keywords = pose, q, moved, keywords
        return torch.from_numpy(pose.stack).to(volume.dtype)

    @staticmethod
    def backward(ctx, grad):
        g = _numpy(grad)
        dvolume = drotations = dshifts = None
        if ctx.needs_input_grad[0]:
            dvolume = torch.from_numpy(
                _fvr.Projector(ctx.moved, **ctx.keywords).adjoint(g)).to(grad.dtype)
        if ctx.needs_input_grad[1] or ctx.needs_input_grad[2]:
            pose = ctx.pose.gradient(g)
            # d loss = omega . Omega for R -> exp([omega]x) R: the matrix gradient 1/2 [Omega]x R
            w = pose[:, :3]
            skew = np.zeros((len(w), 3, 3))
            skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
            skew -= skew.transpose(0, 2, 1)
            drotations = torch.from_numpy(0.5 * skew @ ctx.q).to(grad.dtype)
            dshifts = torch.from_numpy(np.ascontiguousarray(pose[:, 3:])).to(grad.dtype)
        return dvolume, drotations, dshifts, None, None, None


def rotation_matrices(rotations):
    """(V, 3, 3) rotation matrices from a (V, 3) axis-angle tensor (the axis times the angle in
    radians, exp of its cross-product matrix), differentiable; (V, 3, 3) matrices unchanged."""
    if rotations.dim() == 3:
        return rotations
    w = rotations
    zero = torch.zeros_like(w[:, 0])
    k = torch.stack([torch.stack([zero, -w[:, 2], w[:, 1]], -1),
                     torch.stack([w[:, 2], zero, -w[:, 0]], -1),
                     torch.stack([-w[:, 1], w[:, 0], zero], -1)], -2)
    return torch.matrix_exp(k)


def _project_posed(volume, views, rotations, shifts, keywords, spectrum=None):
    if isinstance(views, Projection):
        raise ValueError("rotations and shifts move the views: give them as a list, not a "
                         "Projection")
    views = _views(views)
    n = len(views)
    like = rotations if rotations is not None else (shifts if shifts is not None else volume)
    if rotations is None:
        rotations = torch.eye(3, dtype=like.dtype).expand(n, 3, 3)
    else:
        _check(rotations, "rotations", 3 if rotations.dim() == 3 else 2)
        if tuple(rotations.shape) not in ((n, 3), (n, 3, 3)):
            raise ValueError(f"rotations: shape ({n}, 3) (axis-angle) or ({n}, 3, 3) "
                             f"(matrices) for {n} views, not {tuple(rotations.shape)}")
        rotations = rotation_matrices(rotations)
    if shifts is None:
        shifts = torch.zeros(n, 2, dtype=like.dtype)
    else:
        _check(shifts, "shifts", 2)
        if tuple(shifts.shape) != (n, 2):
            raise ValueError(f"shifts: shape ({n}, 2) for {n} views, not "
                             f"{tuple(shifts.shape)}")
    return _ProjectPose.apply(volume, rotations, shifts, views, keywords, spectrum)


def _projection(views, keywords):
    if isinstance(views, Projection):
        if keywords:
            raise ValueError("a Projection carries its settings: no keywords with it")
        return views
    return Projection(views, **keywords)


def project(volume, views, rotations=None, shifts=None, **keywords):
    """A x: the (V, H, W) projections of a (Z, Y, X) volume tensor, differentiable with respect
    to the volume (the backward is A^T, exact on the same nodes). views: a list of fvr.View (or
    a Projection, reused across calls); keywords as for fvr.Projector.

    rotations: None, a (V, 3) axis-angle tensor (radians) or (V, 3, 3) rotation matrices, each
    turning its view's axes about the view's centre (the volume seen turned by R^T about that
    point). shifts: None, or a (V, 2) tensor moving each image's content along its x axis and
    down its rows, in world units. Both differentiable, from the spectrum's gradient at the
    Gauss rule's nodes gathered with the values (fvr.PoseProjection); views then a list."""
    _check(volume, "volume", 3)
    if rotations is None and shifts is None:
        return _Linear.apply(volume, _projection(views, keywords), False)
    return _project_posed(volume, views, rotations, shifts, keywords)


def backproject(images, views, **keywords):
    """A^T y: the (Z, Y, X) back-projection of a (V, H, W) stack tensor, differentiable with
    respect to the images (the backward is A)."""
    _check(images, "images", 3)
    return _Linear.apply(images, _projection(views, keywords), True)


class SpectrumModule(torch.nn.Module):
    """Projections of one volume. A constant volume (no grad) is transformed once, when the
    module is made or the volume set, and every call projects from that spectrum; a volume
    that requires grad goes through project() each call, so its gradient stays exact.
    keywords as for fvr.Spectrum (tolerance, kernel, precision, threads) and the grid
    (spacing=, origin=, direction=)."""

    def __init__(self, volume, **keywords):
        super().__init__()
        # One set of settings for both paths (fvr.Spectrum's defaults made explicit)
        keywords.setdefault("tolerance", 1e-4)
        keywords.setdefault("spacing", (1.0, 1.0, 1.0))
        keywords.setdefault("origin", (0.0, 0.0, 0.0))
        self.keywords = keywords
        self.volume = volume

    @property
    def volume(self):
        return self._volume

    @volume.setter
    def volume(self, volume):
        _check(volume, "volume", 3)
        self._volume = volume
        self._spectrum = None
        if not volume.requires_grad:
            self._spectrum = _fvr.Spectrum(_numpy(volume), **self.keywords)

    def forward(self, views, rotations=None, shifts=None):
        """The (V, H, W) projections of the views, turned and shifted as project()'s
        rotations= and shifts= (differentiable; the constant volume's spectrum reused)."""
        grid = {k: v for k, v in self.keywords.items() if k in ("spacing", "origin", "direction")}
        z, y, x = self._volume.shape
        settings = {k: v for k, v in self.keywords.items() if k not in grid}
        keywords = dict(grid=(x, y, z), **grid, **settings)
        if rotations is not None or shifts is not None:
            return _project_posed(self._volume, views, rotations, shifts, keywords,
                                  self._spectrum)
        if self._spectrum is not None:
            stack = self._spectrum.project_many(views)
            return torch.from_numpy(stack).to(self._volume.dtype)
        return project(self._volume, views, **keywords)
