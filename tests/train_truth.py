"""Ground truth for the train-diagnosis tests: housing accelerations of a two-stage spur train (32/96 then 48/80,
module 3 mm, 20°), synthesised independently of jgear (numpy only; nothing from ``jgear.discovery`` or
``jgear.signals``).

The rig (drawn once from ``rig_seed``, the same in every record of the rig):

* each mesh's excitation: ``E_s(t) = A_s(t) · Σ_m c_{s,m} cos(m (φ_s(t) + δ_s(t)) + γ_{s,m})`` with φ_1 = 32 θ_in,
  φ_2 = 48 θ_idler = 80 θ_out (rad of mesh cycle), 8 harmonics of random amplitude (falling ~1/m) and phase;
* the healthy run-outs of all four gears: ``A_s = 1 + Σ_gear Σ_{k=1..3} a_k cos(k θ_gear − α_k)`` (a_1 ≈ 1.5 %,
  falling with k) and an engagement-time (phase) modulation ``δ_s = Σ_gear Σ_k Z e_k / r_b sin(k θ_gear − β_k)``
  (e_1 ≈ 8 µm of run-out);
* the housing's transfer from each mesh to each channel: a direct term plus four damped modes (1.9, 4.3, 7.6 and
  12.5 kHz, ζ 3–5 %) with mode shapes random per channel and per mesh, applied in the frequency domain to the
  excitation padded by 50 ms on each side (no wrap-around in the kept part).

Per record: the input speed ``speed_hz·(1 + 0.01 sin(2π·0.6 t + φ))`` with its angle integrated exactly (starting
at a non-zero input angle), white Gaussian sensor noise at ``snr_db`` relative to each channel's clean RMS.

Faults (record only):

* ``eccentricity(shaft, teeth, e, am, psi)``: the mesh of that gear gets ``A ← A · (1 + am cos(θ − ψ))`` and
  ``δ ← δ + Z e / r_b sin(θ − ψ)`` (the teeth engage early on one side, late on the other);
* ``local(shaft, teeth, tooth, depth, impulse)``: while tooth ``tooth`` of that gear is in mesh — a smoothed
  rectangle 1.6 pitches wide in shaft angle, centred on shaft angle ``2π tooth / Z`` counted from the shaft's angle
  at the first sample (input angle / ratio there) — the excitation's amplitude falls by ``depth``, and once per
  revolution at the centre of that window a 50 µs Gaussian force pulse of ``impulse`` times the mesh's first
  harmonic amplitude enters the same transfer (it rings the housing's modes).
"""

from __future__ import annotations

import dataclasses

import numpy as np

FS = 200_000 / 3  # Hz (66,666.67)
MODULE = 3e-3
PRESSURE = np.radians(20.0)
RATIOS = {"input": 1.0, "idler": 1 / 3, "output": 1 / 5}
# (stage, member, teeth, shaft)
GEARS = ((1, "pinion", 32, "input"), (1, "gear", 96, "idler"), (2, "pinion", 48, "idler"), (2, "gear", 80, "output"))
MESHES = {1: (0, 1), 2: (2, 3)}  # stage -> the gear indices of its pinion and gear
HARMONICS = 8
MODES_HZ = (1900.0, 4300.0, 7600.0, 12500.0)
PAD_S = 0.05


def base_radius(teeth: int) -> float:
    return MODULE * teeth / 2 * np.cos(PRESSURE)


def contact_ratio(z1: int, z2: int) -> float:
    """Transverse contact ratio of a standard (addendum = module) spur pair."""
    r1, r2 = MODULE * z1 / 2, MODULE * z2 / 2
    rb1, rb2 = r1 * np.cos(PRESSURE), r2 * np.cos(PRESSURE)
    path = (np.sqrt((r1 + MODULE) ** 2 - rb1 ** 2) + np.sqrt((r2 + MODULE) ** 2 - rb2 ** 2)
            - (r1 + r2) * np.sin(PRESSURE))
    return float(path / (np.pi * MODULE * np.cos(PRESSURE)))


@dataclasses.dataclass(frozen=True)
class Eccentricity:
    gear: int  # index into GEARS
    e: float  # m
    am: float  # relative amplitude modulation
    psi: float  # rad


@dataclasses.dataclass(frozen=True)
class LocalFault:
    gear: int
    tooth: int  # counted from the shaft's angle at the record's first sample
    depth: float = 0.3  # relative fall of the excitation while the tooth is in mesh
    impulse: float = 1.5  # pulse peak / first mesh harmonic amplitude
    width_pitches: float = 1.6


@dataclasses.dataclass(frozen=True)
class Rig:
    harmonics: dict  # stage -> (amp (M,), phase (M,))
    runout_am: np.ndarray  # (4 gears, 3 orders) amplitude
    runout_am_phase: np.ndarray
    runout_e: np.ndarray  # (4, 3) m
    runout_e_phase: np.ndarray
    mode_shape: np.ndarray  # (C, 2 meshes, modes) complex residues
    direct: np.ndarray  # (C, 2)
    damping: np.ndarray  # (modes,)


def make_rig(rig_seed: int = 7, channels: int = 3) -> Rig:
    rng = np.random.default_rng(rig_seed)
    harmonics = {}
    for s in (1, 2):
        m = np.arange(1, HARMONICS + 1)
        amp = rng.uniform(0.5, 1.5, HARMONICS) / m ** 0.7
        harmonics[s] = (amp, rng.uniform(0, 2 * np.pi, HARMONICS))
    k = np.arange(1, 4)
    runout_am = 0.015 * rng.uniform(0.5, 1.5, (4, 3)) / k ** 1.5
    runout_e = 8e-6 * rng.uniform(0.5, 1.5, (4, 3)) / k ** 1.5
    n_modes = len(MODES_HZ)
    shape = rng.normal(size=(channels, 2, n_modes)) * np.exp(1j * rng.uniform(-0.3, 0.3, (channels, 2, n_modes)))
    return Rig(harmonics, runout_am, rng.uniform(0, 2 * np.pi, (4, 3)), runout_e, rng.uniform(0, 2 * np.pi, (4, 3)),
               shape, rng.uniform(0.2, 0.5, (channels, 2)), rng.uniform(0.03, 0.05, n_modes))


def transfer(rig: Rig, f: np.ndarray) -> np.ndarray:
    """(C, 2, F) complex: mesh s -> channel c."""
    fr = np.asarray(MODES_HZ)[:, None]
    modal = fr ** 2 / (fr ** 2 - f[None] ** 2 + 2j * rig.damping[:, None] * fr * f[None])  # (modes, F)
    return rig.direct[:, :, None] + np.einsum("csr,rf->csf", rig.mode_shape, modal)


def input_angle(t: np.ndarray, speed_hz: float, fluctuation: float, phase: float, start: float,
                rate_hz: float = 0.6) -> np.ndarray:
    """θ_in(t) = start + ∫ 2π speed (1 + fluctuation sin(2π rate t' + phase)) dt' from t[0], exactly."""
    w = 2 * np.pi * rate_hz

    def integral(x):
        return x - fluctuation * np.cos(w * x + phase) / w

    return start + 2 * np.pi * speed_hz * (integral(t) - integral(t[0]))


def _window(u: np.ndarray, width: float, soft: float) -> np.ndarray:
    """Smoothed rectangle of ``width`` (rad) centred at 0 on the wrapped angle u."""
    u = (u + np.pi) % (2 * np.pi) - np.pi
    return 0.5 * (np.tanh((u + width / 2) / soft) - np.tanh((u - width / 2) / soft))


def synthesise(rig: Rig, duration: float, speed_hz: float, seed: int, faults=(), snr_db: float = 10.0,
               fluctuation: float = 0.01, start_angle: float = 1.234):
    """One record: (values (C, n) m/s², FS, input angle (n,) rad)."""
    rng = np.random.default_rng(seed)
    n = int(round(duration * FS))
    pad = int(round(PAD_S * FS))
    t = (np.arange(n + 2 * pad) - pad) / FS  # the kept record starts at t = 0
    theta_in = input_angle(t, speed_hz, fluctuation, rng.uniform(0, 2 * np.pi), start_angle)
    theta0 = theta_in[pad]  # input angle at the record's first sample
    shaft = {name: theta_in * r for name, r in RATIOS.items()}  # absolute shaft angles
    rel = {name: (theta_in - theta0) * r for name, r in RATIOS.items()}  # from the record's first sample
    k = np.arange(1, 4)
    excitation = []
    for s, (ip, ig) in MESHES.items():
        zp, sp = GEARS[ip][2], GEARS[ip][3]
        phi = zp * shaft[sp]
        am = np.ones_like(t)
        delta = np.zeros_like(t)
        for i in (ip, ig):
            z, sh = GEARS[i][2], GEARS[i][3]
            th = shaft[sh][None] * k[:, None]
            am += (rig.runout_am[i][:, None] * np.cos(th - rig.runout_am_phase[i][:, None])).sum(0)
            index = z * rig.runout_e[i][:, None] / base_radius(z)  # engagement-time phase, rad of mesh cycle
            delta += (index * np.sin(th - rig.runout_e_phase[i][:, None])).sum(0)
        pulses = np.zeros_like(t)
        amp, gam = rig.harmonics[s]
        for f in faults:
            if f.gear not in (ip, ig):
                continue
            z, sh = GEARS[f.gear][2], GEARS[f.gear][3]
            if isinstance(f, Eccentricity):
                am *= 1 + f.am * np.cos(shaft[sh] - f.psi)
                delta += z * f.e / base_radius(z) * np.sin(shaft[sh] - f.psi)
            else:
                pitch = 2 * np.pi / z
                centre = f.tooth * pitch
                am *= 1 - f.depth * _window(rel[sh] - centre, f.width_pitches * pitch, 0.15 * pitch)
                revs = np.arange(np.ceil((rel[sh][0] - centre) / (2 * np.pi)),
                                 np.floor((rel[sh][-1] - centre) / (2 * np.pi)) + 1)
                times = np.interp(centre + 2 * np.pi * revs, rel[sh], t)
                tau = 50e-6
                for tn in times:
                    near = np.abs(t - tn) < 6 * tau
                    pulses[near] += f.impulse * amp[0] * np.exp(-0.5 * ((t[near] - tn) / tau) ** 2)
        m = np.arange(1, HARMONICS + 1)[:, None]
        wave = (amp[:, None] * np.cos(m * (phi + delta)[None] + gam[:, None])).sum(0)
        excitation.append(am * wave + pulses)
    spectra = np.fft.rfft(np.stack(excitation), axis=-1)  # (2, F)
    h = transfer(rig, np.fft.rfftfreq(t.size, 1 / FS))  # (C, 2, F)
    clean = np.fft.irfft(np.einsum("csf,sf->cf", h, spectra), n=t.size, axis=-1)[:, pad:pad + n]
    rms = np.sqrt(np.mean(clean ** 2, axis=1, keepdims=True))
    noise = rng.normal(size=clean.shape) * rms * 10 ** (-snr_db / 20)
    return clean + noise, FS, theta_in[pad:pad + n]
