"""examples/python/register.py recovers the shared MRI's pose from one projection: under 0.1
degrees and 0.1 voxel within 200 iterations from a 12-degree start. Skipped without torch or
the shared data."""

import os
import re
import subprocess
import sys

import pytest

pytest.importorskip("torch")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MRI = os.path.join(ROOT, "..", "shared", "data", "stroke_T1.nii.gz")


@pytest.mark.skipif(not os.path.exists(MRI), reason="../shared/data/stroke_T1.nii.gz is absent")
def test_registration_converges():
    out = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "python", "register.py"),
                          MRI, "--iterations", "200"], capture_output=True, text=True,
                         timeout=600, env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    m = re.search(r"pose error ([0-9.]+) deg and ([0-9.]+) voxels after (\d+) iterations",
                  out.stdout)
    assert m, out.stdout[-2000:]
    assert float(m.group(1)) < 0.1 and float(m.group(2)) < 0.1 and int(m.group(3)) <= 200
