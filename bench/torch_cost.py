"""The cost of fvr.torch's gradient with respect to the volume: the median time of a forward
projection alone and of forward plus backward, and the process's peak memory after each, for
one 256^2 view of a 128^3 volume of blobs (issue figures in bench/results/torch-cost-vm.txt).

    PYTHONPATH=build/python python3 bench/torch_cost.py forward|backward [THREADS]
"""

import resource
import sys
import time

import torch

import fvr
import fvr.torch as ft


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "forward"
    threads = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    n = 128
    volume = fvr.phantom("blobs", n)[0]
    like = {"size": (n, n, n), "spacing": (1, 1, 1), "origin": (0, 0, 0)}
    views = fvr.random_views(like, 1, size=(256, 256), pixel_spacing=0.5, seed=3)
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
    print(f"{mode}: median {sorted(times)[len(times) // 2] * 1e3:.1f} ms, peak {peak:.0f} MiB")


if __name__ == "__main__":
    main()
