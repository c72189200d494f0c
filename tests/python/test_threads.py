"""Threads from Python: the threads= argument, and one Spectrum shared by Python threads (the
GIL released while each renders)."""

import math
import sys
import threading
import time

import numpy as np

import fvr
from conftest import Blobs, rel_max


def make_volume():
    return Blobs((32, 30, 28), (1.0, 1.1, 0.9), (0, 0, 0), count=3, seed=11).volume()


def test_threads_argument():
    vol = make_volume()
    one = fvr.Spectrum(vol, threads=1)
    two = fvr.Spectrum(vol, threads=2)
    assert one.threads == 1 and two.threads == 2
    for kwargs in (dict(), dict(view_dir=(1, 1, -0.3)), dict(azimuth=70, elevation=-25)):
        a = one.project(**kwargs)
        b = two.project(**kwargs)
        assert rel_max(a, b) <= 1e-6


def test_python_threads_share_a_spectrum():
    s = fvr.Spectrum(make_volume(), threads=1)
    views = [s.view(azimuth=a, elevation=15, size=(48, 40)) for a in range(0, 360, 30)]
    serial = [s.project(v) for v in views]
    results = {}
    errors = []

    def render(k):
        try:
            for rep in range(2):
                for i in range(k, len(views), 2):
                    results[(i, rep)] = s.project(views[i])
        except Exception as e:  # reported below: a thread's failure must fail the test
            errors.append(e)

    threads = [threading.Thread(target=render, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(results) == 2 * len(views)
    for (i, _), image in results.items():
        assert np.array_equal(image, serial[i])


def test_gil_released_while_rendering():
    # While one thread is inside one long C++ call, Python code runs on another. With the GIL
    # held, the main thread would stop for the whole call and run only in the switch interval
    # after it: no timestamp of the main thread in the middle half of the call. The call is
    # made at least 0.2 s long (40 switch intervals) by repeating views, measured first, so that
    # a loaded machine or a fast one changes the margin, never the verdict.
    sys.setswitchinterval(0.005)
    s = fvr.Spectrum(make_volume(), threads=1)
    views = [s.view(azimuth=a, elevation=20, size=(256, 256)) for a in range(0, 360, 10)]
    t0 = time.perf_counter()
    s.project_many(views[:4])
    per_view = (time.perf_counter() - t0) / 4
    views = views * max(1, math.ceil(0.2 / (per_view * len(views))))
    window = {}

    def render():
        window["start"] = time.perf_counter()
        s.project_many(views)
        window["end"] = time.perf_counter()

    worker = threading.Thread(target=render)
    stamps = []
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    start, end = window["start"], window["end"]
    quarter = (end - start) / 4
    assert end - start > 8 * sys.getswitchinterval()
    assert sum(start + quarter < t < end - quarter for t in stamps) > 100
