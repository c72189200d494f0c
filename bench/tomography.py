"""The reconstruction benchmark: fvr reconstruct (fourier, cg preconditioned and plain,
cg --nonneg) against filtered back-projection (scikit-image's iradon, slice by slice) on the
same sinograms, in one run.

For each case: the true volume (fvr phantom), 180 or 360 views over 180 degrees about the z
axis (fvr render --tilt-axis 0,0,1 --orbit V --arc 180 --stack --geometry), optionally a noisy
copy (transmission model: counts ~ Poisson(I0 exp(-s p)), p_noisy = -ln(max(counts,1)/I0)/s,
I0 = 1e4, s such that the largest line integral transmits 5 %), every reconstruction timed as a
whole process and compared with the truth inside the field of view (the cylinder of radius N/2
about the tilt axis through the volume's centre): relative L2 error. Prints a markdown table
and one JSON line per result; writes the central slices of one case as PNGs."""
import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mha  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
I0 = 1e4
TRANSMISSION = 0.05  # of the largest line integral


def cpu_model():
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def timed(cmd):
    """Runs a command, returns its wall time in seconds (whole process); raises on failure."""
    start = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seconds = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}{r.stderr}")
    return seconds


def fov_mask(n):
    """The field of view: voxels within N/2 of the tilt axis through the volume's centre."""
    c = (n - 1) / 2
    y, x = np.mgrid[:n, :n]
    disc = (x - c) ** 2 + (y - c) ** 2 <= (n / 2) ** 2
    return np.broadcast_to(disc, (n, n, n))


def relative_l2(volume, truth, mask):
    d = (volume.astype(np.float64) - truth)[mask]
    return float(np.linalg.norm(d) / np.linalg.norm(truth[mask]))


def add_noise(stack_path, out_path, seed):
    """The transmission-model noisy copy of a stack; returns the scale s."""
    p, spacing, origin = mha.read(stack_path)
    p = p.astype(np.float64)
    s = -math.log(TRANSMISSION) / p.max()
    rng = np.random.default_rng(seed)
    counts = rng.poisson(I0 * np.exp(-s * p))
    noisy = -np.log(np.maximum(counts, 1) / I0) / s
    mha.write(out_path, noisy, spacing, origin)
    return s


def save_png(path, image, lo, hi):
    from PIL import Image
    g = np.clip((image - lo) / (hi - lo), 0, 1)
    Image.fromarray(np.round(g * 255).astype(np.uint8)[::-1]).save(path, optimize=True)


def run_case(args, work, phantom, n, views, noisy, methods, results, pictures=None):
    fvr = args.fvr
    name = f"{phantom} {n}^3, {views} views" + (", noisy" if noisy else "")
    tag = f"{phantom}-{n}-{views}"
    truth_path = os.path.join(work, f"{tag}-truth.mha")
    stack = os.path.join(work, f"{tag}-stack.mha")
    geometry = os.path.join(work, f"{tag}-views.json")
    width = math.ceil(n * math.sqrt(2)) + 2
    if width % 2 == 0:
        width += 1  # odd: the image centre on a pixel, as iradon's detector centre
    if not os.path.exists(stack):
        timed([fvr, "phantom", phantom, "--size-3d", str(n), "-q", "-o", truth_path])
        render_s = timed([fvr, "render", "--phantom", phantom, "--size-3d", str(n), "-q",
                          "--tilt-axis", "0,0,1", "--orbit", str(views), "--arc", "180",
                          "--size", f"{width}x{n}", "--pixel-spacing", "1", "--stack", stack,
                          "--geometry", geometry])
        print(f"# {tag}: rendered {views} views of {width}x{n} in {render_s:.2f} s",
              file=sys.stderr)
    truth, _, _ = mha.read(truth_path)
    truth = truth.astype(np.float64)
    mask = fov_mask(n)
    data = stack
    extra = {}
    if noisy:
        data = os.path.join(work, f"{tag}-noisy.mha")
        extra["scale_s"] = add_noise(stack, data, seed=n * 1000 + views)
        extra["I0"] = I0
    for label, cmd in methods:
        out = os.path.join(work, f"{tag}-{'noisy' if noisy else 'clean'}-{label}.mha")
        if cmd == "fbp":
            procs = int(label.split("x")[1]) if "x" in label else 1
            full = [sys.executable, os.path.join(HERE, "fbp.py"), data, "--geometry", geometry,
                    "--like", truth_path, "-o", out, "--processes", str(procs)]
        else:
            full = [fvr, "reconstruct", data, "--geometry", geometry, "--like", truth_path,
                    "-q", "-o", out] + cmd
        seconds = timed(full)
        rec, _, _ = mha.read(out)
        err = relative_l2(rec, truth, mask)
        row = {"case": name, "phantom": phantom, "n": n, "views": views, "noisy": noisy,
               "method": label, "seconds": round(seconds, 3), "error": float(f"{err:.4g}"), **extra}
        results.append(row)
        print(json.dumps(row), flush=True)
        if label == "fbp" and not noisy:
            check_conventions(name, rec, truth, mask, err)
        if pictures is not None and label in pictures:
            pictures[label] = rec[n // 2].astype(np.float64)
        os.remove(out)
    if pictures is not None:
        pictures["truth"] = truth[n // 2]


def check_conventions(name, rec, truth, mask, err):
    """The peer's geometry is right when its noiseless FBP is closer to the truth than the
    same volume flipped or transposed in the slice or along the axis."""
    others = {"z flipped": rec[::-1], "x flipped": rec[:, :, ::-1], "y flipped": rec[:, ::-1],
              "x and y swapped": rec.transpose(0, 2, 1)}
    errs = {k: relative_l2(v, truth, mask) for k, v in others.items()}
    ok = all(err < e for e in errs.values())
    print(f"# FBP convention check, {name}: error {err:.4f}; "
          + ", ".join(f"{k} {e:.4f}" for k, e in errs.items())
          + (": consistent" if ok else ": INCONSISTENT"), flush=True)
    if not ok:
        raise SystemExit("the FBP's geometry disagrees with fvr's views")


def table(results):
    lines = ["| case | method | wall time (s) | relative L2 error in the FOV |",
             "|---|---|---:|---:|"]
    for r in results:
        lines.append(f"| {r['case']} | {r['method']} | {r['seconds']:.2f} | {r['error']:.3g} |")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fvr", default=os.path.join(ROOT, "build", "fvr"))
    p.add_argument("--images", default=os.path.join(ROOT, "docs", "images"),
                   help="folder for the central-slice PNGs ('' for none)")
    p.add_argument("--cg-256", action="store_true", help="also cg on the 256^3 goal case")
    p.add_argument("--quick", action="store_true", help="the 128^3 Shepp-Logan case only")
    a = p.parse_args()
    print(f"# machine: {cpu_model()}, {os.cpu_count()} hardware threads; fvr with its default "
          f"threads (all), the peer in 1 and in 2 processes", flush=True)
    fourier = ("fourier", ["--method", "fourier"])
    cg = ("cg10", ["--method", "cg", "--iterations", "10"])
    plain = ("cg10-plain", ["--method", "cg", "--iterations", "10", "--no-precondition"])
    cgnn = ("cg10-nonneg", ["--method", "cg", "--nonneg", "--iterations", "10"])
    fbp1 = ("fbp", "fbp")
    fbp2 = ("fbp-x2", "fbp")
    allm = [fourier, cg, plain, cgnn, fbp1, fbp2]
    results = []
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fvr-tomography-") as work:
        pictures = {"fourier": None, "cg10": None, "fbp": None}
        run_case(a, work, "shepp-logan", 128, 180, False, allm, results, pictures)
        if a.images:
            lo, hi = 0.95, 1.10
            for label, image in pictures.items():
                save_png(os.path.join(a.images, f"tomography_{label}.png"), image, lo, hi)
        if not a.quick:
            run_case(a, work, "shepp-logan", 128, 180, True, allm, results)
            run_case(a, work, "blobs", 128, 180, False, allm, results)
            run_case(a, work, "blobs", 128, 180, True, allm, results)
            goal = [fourier, fbp1, fbp2] + ([cg, plain] if a.cg_256 else [])
            run_case(a, work, "shepp-logan", 256, 360, False, goal, results)
    print()
    print(table(results))
    print(f"\n# total {time.perf_counter() - start:.0f} s")
    goals(results)


def goals(results):
    def get(case_prefix, method):
        for r in results:
            if r["case"] == case_prefix and r["method"] == method:
                return r
        return None

    for case in ("shepp-logan 128^3, 180 views", "blobs 128^3, 180 views"):
        c, f = get(case, "cg10"), get(case, "fbp")
        if c and f:
            print(f"# goal cg < FBP error, {case}: {c['error']:.3g} vs {f['error']:.3g} "
                  f"(ratio {c['error'] / f['error']:.3g}): {'holds' if c['error'] < f['error'] else 'fails'}")
    case = "shepp-logan 256^3, 360 views"
    fo = get(case, "fourier")
    for label in ("fbp", "fbp-x2"):
        fb = get(case, label)
        if fo and fb:
            er, tr = fo["error"] / fb["error"], fo["seconds"] / fb["seconds"]
            ok = er <= 1.2 and tr <= 0.2
            print(f"# goal fourier within 1.2x of {label}'s error in <= 1/5 of its time, {case}: "
                  f"error ratio {er:.2f}, time ratio {tr:.3f}: {'holds' if ok else 'fails'}")


if __name__ == "__main__":
    main()
