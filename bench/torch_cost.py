"""The cost of fvr.torch's gradients, for one 256^2 view of a 128^3 volume of blobs (figures
in bench/results/torch-cost-vm.txt).

    PYTHONPATH=build/python python3 bench/torch_cost.py forward|backward [THREADS]
    PYTHONPATH=build/python python3 bench/torch_cost.py pose [THREADS]

forward, backward: the volume's gradient; the median time of a forward projection alone or of
forward plus backward, and the process's peak memory after it. pose: a constant volume's
spectrum (SpectrumModule), the median time of the forward alone and of forward plus backward
with respect to the view's rotation and shift, the calls alternating, and their ratio.
"""

import resource
import sys
import time

import torch

import fvr
import fvr.torch as ft


def median(times):
    return sorted(times)[len(times) // 2] * 1e3


def pose(volume, views, threads):
    module = ft.SpectrumModule(torch.tensor(volume), threads=threads, tolerance=1e-3)
    w = torch.randn(1, 256, 256)
    rotation = torch.tensor([[0.05, -0.02, 0.1]], requires_grad=True)
    shift = torch.tensor([[0.3, -0.2]], requires_grad=True)
    plain, posed = [], []
    for _ in range(15):
        t0 = time.perf_counter()
        module(views)
        plain.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        y = module(views, rotations=rotation, shifts=shift)
        (y * w).sum().backward()
        posed.append(time.perf_counter() - t0)
        rotation.grad = shift.grad = None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"pose: forward alone median {median(plain):.1f} ms, forward + backward for the pose "
          f"{median(posed):.1f} ms, ratio {median(posed) / median(plain):.2f}, peak {peak:.0f} MiB")


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "forward"
    threads = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    n = 128
    volume = fvr.phantom("blobs", n)[0]
    like = {"size": (n, n, n), "spacing": (1, 1, 1), "origin": (0, 0, 0)}
    views = fvr.random_views(like, 1, size=(256, 256), pixel_spacing=0.5, seed=3)
    if mode == "pose":
        return pose(volume, views, threads)
    p = ft.Projection(views, grid=(n, n, n), spacing=(1, 1, 1), origin=(0, 0, 0), threads=threads)
    x = torch.tensor(volume, requires_grad=mode == "backward")
    w = torch.randn(1, 256, 256)
    times = []
    for _ in range(9):
        t0 = time.perf_counter()
        y = ft.project(x, p)
        if mode == "backward":
            (y * w).sum().backward()
            x.grad = None
        times.append(time.perf_counter() - t0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{mode}: median {median(times):.1f} ms, peak {peak:.0f} MiB")


if __name__ == "__main__":
    main()
