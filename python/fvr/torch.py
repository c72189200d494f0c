"""fvr for PyTorch: projections of a volume tensor as autograd functions (docs/python.md).

project(volume, views, ...) is A x, the views' line-integral images of a (Z, Y, X) float32 or
float64 CPU tensor, as a (V, H, W) tensor of its dtype; its backward with respect to the
volume is the exact adjoint A^T on the same nodes and settings (fvr.Projector). backproject
is A^T with A as its backward. SpectrumModule keeps the spectrum of a constant volume and
projects views from it. Imported only where torch is installed (Debian's python3-torch).

project(volume, views, shifts=...) moves each view's image by an in-plane shift, a (V, 2) tensor
in world units, and differentiates with respect to it too: the images' exact derivatives along
their axes come from the same Gauss rule, each node times 2 pi i k (fvr.Projector's
derivative=), with no finite differences.

Not differentiable yet: the views' rotations, and the depth-cue and shading parameters; no GPU
path (a CUDA tensor raises ValueError).
"""

import torch

from . import _fvr

__all__ = ["project", "backproject", "Projection", "SpectrumModule"]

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


class _Project(torch.autograd.Function):
    @staticmethod
    def forward(ctx, volume, projection):
        ctx.projection = projection
        return projection.forward(volume).to(volume.dtype)

    @staticmethod
    def backward(ctx, grad):
        return ctx.projection.adjoint(grad.to(grad.dtype)).to(grad.dtype), None


class _Backproject(torch.autograd.Function):
    @staticmethod
    def forward(ctx, images, projection):
        ctx.projection = projection
        return projection.adjoint(images).to(images.dtype)

    @staticmethod
    def backward(ctx, grad):
        return ctx.projection.forward(grad).to(grad.dtype), None


def _shifted(views, shifts):
    """The views with their images' content moved by shifts (V, 2) in world units: along each
    image's x axis (right) and its y axis (rows, downwards, -up). Moving the content by s moves
    the view's centre by -s."""
    out = []
    for v, (sx, sy) in zip(views, shifts):
        c, right, up = (np.array(t) for t in (v.center, v.right, v.up))
        out.append({"view_dir": v.view_dir, "up": v.up, "size": v.size,
                    "pixel_spacing": v.pixel_spacing,
                    "center": tuple(c - sx * right + sy * up)})
    return out


class _ProjectShifted(torch.autograd.Function):
    @staticmethod
    def forward(ctx, volume, shifts, views, keywords):
        moved = _shifted(_fvr.Projector(views, **keywords).views, _numpy(shifts).astype(float))
        ctx.moved, ctx.keywords = moved, keywords
        ctx.save_for_backward(volume)
        return torch.from_numpy(_fvr.Projector(moved, **keywords).forward(_numpy(volume))).to(
            volume.dtype)

    @staticmethod
    def backward(ctx, grad):
        (volume,) = ctx.saved_tensors
        g = _numpy(grad)
        dvolume = dshifts = None
        if ctx.needs_input_grad[0]:
            dvolume = torch.from_numpy(
                _fvr.Projector(ctx.moved, **ctx.keywords).adjoint(g)).to(grad.dtype)
        if ctx.needs_input_grad[1]:
            # I_s(p) = I(p - s): d I_s / d s = -(the image's derivative along that axis)
            x = _numpy(volume)
            columns = []
            for axis in (1, 2):
                d = _fvr.Projector(ctx.moved, **ctx.keywords, derivative=axis).forward(x)
                columns.append(-(d * g).sum(axis=(1, 2)))
            dshifts = torch.from_numpy(np.stack(columns, axis=1)).to(grad.dtype)
        return dvolume, dshifts, None, None


def _projection(views, keywords):
    if isinstance(views, Projection):
        if keywords:
            raise ValueError("a Projection carries its settings: no keywords with it")
        return views
    return Projection(views, **keywords)


def project(volume, views, shifts=None, **keywords):
    """A x: the (V, H, W) projections of a (Z, Y, X) volume tensor, differentiable with respect
    to the volume (the backward is A^T, exact on the same nodes). views: a list of fvr.View (or
    a Projection, reused across calls); keywords as for fvr.Projector. shifts: None, or a (V, 2)
    tensor moving each image's content along its x axis and its y axis (rows, downwards), in
    world units, differentiable too (views then a list, not a Projection)."""
    _check(volume, "volume", 3)
    if shifts is None:
        return _Project.apply(volume, _projection(views, keywords))
    _check(shifts, "shifts", 2)
    if isinstance(views, Projection):
        raise ValueError("shifts move the views: give them as a list, not a Projection")
    if shifts.shape[0] != len(views) or shifts.shape[1] != 2:
        raise ValueError(f"shifts: shape ({len(views)}, 2) for {len(views)} views, not "
                         f"{tuple(shifts.shape)}")
    return _ProjectShifted.apply(volume, shifts, views, keywords)


def backproject(images, views, **keywords):
    """A^T y: the (Z, Y, X) back-projection of a (V, H, W) stack tensor, differentiable with
    respect to the images (the backward is A)."""
    _check(images, "images", 3)
    return _Backproject.apply(images, _projection(views, keywords))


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

    def forward(self, views):
        if self._spectrum is not None:
            stack = self._spectrum.project_many(views)
            return torch.from_numpy(stack).to(self._volume.dtype)
        grid = {k: v for k, v in self.keywords.items() if k in ("spacing", "origin", "direction")}
        z, y, x = self._volume.shape
        settings = {k: v for k, v in self.keywords.items() if k not in grid}
        return project(self._volume, views, grid=(x, y, z), **grid, **settings)
