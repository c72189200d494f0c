"""Particles of a Gaussian-blob map as a cryo-EM data set, from the closed form: each image the
blobs' analytic projection spectrum times RELION's CTF (its definitions written out here), at
RELION's pixel geometry, with white noise, and the STAR file that describes them. Shared by the
RELION tests and bench/relion_reconstruct.py."""

import math
import os

import numpy as np

import fvr
from conftest import Blobs


def euler(rot, tilt, psi):
    """RELION's Euler matrix: Rz(psi) Ry(tilt) Rz(rot), passive rotations."""
    def rz(a):
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])

    def ry(a):
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    return rz(psi) @ ry(tilt) @ rz(rot)


def ctf(kx, ky, c):
    """RELION's CTF at frequencies (1/Å) along the image's columns and rows (positive at the
    origin: amplitude contrast adds to the projection)."""
    defocus_u, defocus_v, angle, voltage, cs, q0 = c
    v = voltage * 1e3
    lam = 12.2643247 / math.sqrt(v * (1 + v * 0.978466e-6))
    u2 = kx * kx + ky * ky
    a = np.arctan2(ky, kx) - math.radians(angle)
    df = 0.5 * (defocus_u + defocus_v) + 0.5 * (defocus_u - defocus_v) * np.cos(2 * a)
    chi = math.pi * lam * df * u2 - math.pi / 2 * cs * 1e7 * lam**3 * u2 * u2
    return np.sin(chi + math.atan(q0 / math.sqrt(1 - q0 * q0)))


def particle_image(blobs, pose, c, n, ps, period):
    """The closed-form projection's spectrum times the CTF, inverse transformed on a period
    far wider than the box and the CTF's point spread, then cropped to the box: RELION's
    pixel (i, j) lies at the centre voxel n/2 plus the shift plus (i - n/2, j - n/2) ps along
    the Euler matrix's first two rows."""
    rot, tilt, psi, ox, oy = pose
    a = euler(rot, tilt, psi)
    k = np.fft.fftfreq(period, d=ps)
    spectrum = np.zeros((period, period), complex)
    centre = np.full(3, n // 2 * ps)
    for amp, m, s in blobs.blobs:
        u, v = (m - centre) @ a[0] - ox, (m - centre) @ a[1] - oy
        gx = np.exp(-2 * math.pi**2 * s * s * k * k - 2j * math.pi * k * u)
        gy = np.exp(-2 * math.pi**2 * s * s * k * k - 2j * math.pi * k * v)
        spectrum += amp * math.sqrt(2 * math.pi) * s * 2 * math.pi * s * s * np.outer(gy, gx)
    if c is not None:
        spectrum *= ctf(k[None, :], k[:, None], c)
    image = np.fft.ifft2(spectrum).real / (ps * ps)
    rows = np.arange(n) - n // 2
    return image[np.ix_(rows % period, rows % period)]


def write_star(path, poses, ctfs, n, ps, stack="particles.mrcs"):
    """A RELION 3.1 STAR file: one optics group (300 kV, Cs 2.7 mm, Q0 0.1) and the particles'
    poses (rot, tilt, psi, shifts in Å) and defoci (U, V, angle), image k of `stack`."""
    rows = "\n".join(f"{k + 1:06d}@{stack} {r} {t} {p} {ox} {oy} {du} {dv} {da} 1"
                     for k, ((r, t, p, ox, oy), (du, dv, da, *_)) in enumerate(zip(poses, ctfs)))
    open(path, "w").write(f"""
data_optics
loop_
_rlnOpticsGroup #1
_rlnOpticsGroupName #2
_rlnAmplitudeContrast #3
_rlnSphericalAberration #4
_rlnVoltage #5
_rlnImagePixelSize #6
_rlnImageSize #7
_rlnImageDimensionality #8
1 opticsGroup1 0.1 2.7 300 {ps} {n} 2

data_particles
loop_
_rlnImageName #1
_rlnAngleRot #2
_rlnAngleTilt #3
_rlnAnglePsi #4
_rlnOriginXAngst #5
_rlnOriginYAngst #6
_rlnDefocusU #7
_rlnDefocusV #8
_rlnDefocusAngle #9
_rlnOpticsGroup #10
{rows}
""")


def particles(n, count, snr, ps, seed, d, defocus=(1e4, 3e4)):
    """Writes map.mrc (the truth), particles.mrcs and particles.star into d; returns the map."""
    rng = np.random.default_rng(seed)
    blobs = Blobs((n, n, n), (ps, ps, ps), (0, 0, 0), count=8, seed=seed)
    truth = blobs.volume()
    fvr.write_volume(os.path.join(d, "map.mrc"), truth, spacing=(ps, ps, ps), origin=(0, 0, 0))
    poses, ctfs = [], []
    for _ in range(count):
        poses.append((float(rng.uniform(-180, 180)), math.degrees(math.acos(rng.uniform(-1, 1))),
                      float(rng.uniform(-180, 180)), float(rng.uniform(-3, 3)) * ps,
                      float(rng.uniform(-3, 3)) * ps))
        du = float(rng.uniform(*defocus))
        ctfs.append((du, du - float(rng.uniform(0, 500)), float(rng.uniform(0, 180)), 300, 2.7, 0.1))
    # The period: the box, the blobs' shifts and twice the CTF's reach at the corner frequency
    reach = 0.0197 * defocus[1] * math.sqrt(0.5) / ps / ps
    period = int(2 ** math.ceil(math.log2(n + 2 * reach + 16)))
    stack = np.empty((count, n, n), np.float32)
    for k in range(count):
        stack[k] = particle_image(blobs, poses[k], ctfs[k], n, ps, period)
    # One noise level for every image, the images' mean variance over it the SNR
    if snr > 0:
        sigma = math.sqrt(float(np.mean(np.var(stack, axis=(1, 2)))) / snr)
        for k in range(count):
            stack[k] += rng.normal(0, sigma, (n, n)).astype(np.float32)
    fvr.write_volume(os.path.join(d, "particles.mrcs"), stack, spacing=(ps, ps, ps),
                     origin=(0, 0, 0))
    write_star(os.path.join(d, "particles.star"), poses, ctfs, n, ps)
    return truth


