"""Recovers the pose of a volume from one projection by gradient descent through fvr.torch.

The target is the projection of the volume turned by 12 degrees about an oblique axis and
shifted in the image plane; the search starts from the untouched pose and follows the exact
gradient of the squared image difference with respect to the view's rotation (axis-angle) and
in-plane shift. Prints the pose error and the time of every iteration.

    PYTHONPATH=build/python python3 examples/python/register.py [VOLUME] [--threads N]
        [--size PIXELS] [--iterations N]

VOLUME defaults to the shared data's brain MRI (stroke_T1.nii.gz, 124 x 160 x 140, 1 mm).
"""

import argparse
import math
import os
import sys
import time

import numpy as np
import torch

import fvr
import fvr.torch as ft

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT = os.path.join(HERE, "..", "..", "..", "shared", "data", "stroke_T1.nii.gz")


def angle_degrees(a, b):
    """The angle of the rotation between two rotation matrices."""
    c = (np.trace(a @ b.T) - 1) / 2
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("volume", nargs="?", default=DEFAULT)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--iterations", type=int, default=200)
    args = p.parse_args()
    if not os.path.exists(args.volume):
        sys.exit(f"register.py: no volume at {args.volume}")
    torch.set_num_threads(1)  # (fvr's threads do the work; idle torch threads would spin)

    voxels, geometry = fvr.read_volume(args.volume)
    voxels = voxels / voxels.max()
    module = ft.SpectrumModule(torch.tensor(voxels), spacing=geometry["spacing"],
                               origin=geometry["origin"], direction=geometry["direction"],
                               threads=args.threads, tolerance=1e-3)
    # One view of the whole volume at size^2 (the shared MRI: 1.8 mm pixels at 128^2)
    view = fvr.orbit_views(geometry, 1, view_dir=(0.3, 1, -0.2), up=(0, 0, 1))[0]
    view = fvr.View(view_dir=view.view_dir, up=view.up, center=view.center,
                    size=(args.size, args.size),
                    pixel_spacing=view.pixel_spacing * max(view.size) / args.size)
    voxel = min(geometry["spacing"])

    # The truth: 12 degrees about an oblique axis, the content moved (3, -2) mm
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14)
    true_rotation = torch.tensor(np.array([axis * math.radians(12)]))
    true_shift = torch.tensor([[3.0, -2.0]])
    with torch.no_grad():
        target = module([view], rotations=true_rotation, shifts=true_shift)
    true_matrix = ft.rotation_matrices(true_rotation)[0].numpy()

    rotation = torch.zeros(1, 3, dtype=torch.float64, requires_grad=True)
    shift = torch.zeros(1, 2, dtype=torch.float64, requires_grad=True)
    # Adam's steps in radians and millimetres, shrinking as the pose settles
    optimiser = torch.optim.Adam([{"params": [rotation], "lr": 0.02},
                                  {"params": [shift], "lr": 1.0}])
    schedule = torch.optim.lr_scheduler.ExponentialLR(optimiser, gamma=0.97)
    print(f"{args.volume}: {voxels.shape[::-1]} voxels, {args.size}^2 view, "
          f"{args.threads} threads")
    print(" iter     loss   rotation error (deg)   shift error (voxels)   ms")
    times = []
    for it in range(1, args.iterations + 1):
        t0 = time.perf_counter()
        optimiser.zero_grad()
        image = module([view], rotations=rotation.float(), shifts=shift.float())
        loss = ((image - target) ** 2).mean()
        loss.backward()
        optimiser.step()
        schedule.step()
        times.append(time.perf_counter() - t0)
        with torch.no_grad():
            m = ft.rotation_matrices(rotation)[0].numpy()
            rot_err = angle_degrees(m, true_matrix)
            shift_err = float(torch.linalg.norm(shift - true_shift)) / voxel
        print(f"{it:5d} {loss.item():9.3e} {rot_err:14.4f} {shift_err:22.4f} "
              f"{times[-1] * 1e3:10.1f}")
        if rot_err < 0.1 and shift_err < 0.1:
            break
    print(f"pose error {rot_err:.3f} deg and {shift_err:.3f} voxels after {it} iterations; "
          f"median {sorted(times)[len(times) // 2] * 1e3:.1f} ms per iteration")


if __name__ == "__main__":
    main()
