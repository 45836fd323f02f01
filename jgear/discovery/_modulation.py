"""Causes as modulations of a gear's mesh excitation, seen in its own shaft's order lines.

A gear of Z teeth on a shaft excites the housing at its mesh harmonics m·Z (shaft orders). Whatever the gear does
once per revolution of its shaft modulates that excitation: the vibration near harmonic m is
``Re[C_m (1 + a_m(θ)) e^{i m Z θ}]`` with θ the shaft angle and C_m the carrier the transfer path gives (McFadden &
Smith; Randall). The modulation's Fourier coefficients M_k(m) set the sideband lines: line m·Z + k = C_m · M_k(m).
The carriers C_m come from the record itself (so the transfer from the mesh to each sensor, unknown on a real rig,
is never modelled); the modulation is a property of the gear and the same on every channel and every harmonic,
which is what a cause has to satisfy and what the healthy rig's own sideband scatter does not.

- **Eccentricity** (a geometric run-out of the gear on its shaft): the centre distance and the load vary once per
  revolution (amplitude modulation, the same on every harmonic) and the teeth engage early on one side and late
  on the other (engagement-time modulation: tooth j's mesh phase moves by Z·e·sin(θ_j − ψ)/r_b, i.e. a phase
  modulation whose index grows with the harmonic number m). Lines k = ±1, ±2:
  ``M_k(m) = u_k + i·m·v_k`` (complex u_k, v_k); the eccentricity is e = r_b·(|v_1| + |v_−1|)/Z.
- **Local tooth damage** at tooth j (crack, pitting, chip, breakage): the excitation changes only while tooth j is
  in mesh, a window of the engagement's width centred on the tooth: ``a(θ) = d·w(θ − θ_j)`` with w a Gaussian of
  standard deviation σ (rad), peak 1: ``M_k = d·σ/√(2π)·exp(−k²σ²/2)·exp(−i k θ_j)`` for |k| = 1…K (complex d:
  the change in amplitude and in phase). The window's width tells the kind: the whole engagement (ε pitches) for a
  crack or a broken tooth, the tip part of it ((ε − 1) pitches, the double-contact zone at the tip) for a chip,
  the single-contact zone ((2 − ε) pitches) for pitting.
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class FamilyLines:
    """The sideband lines of one gear on its shaft's TSA: harmonic number m (1-based) and sideband k of every line,
    and its position in the shaft's line set."""

    harmonic: np.ndarray  # (n,) int, m
    sideband: np.ndarray  # (n,) int, k
    order: np.ndarray  # (n,) int, m·Z + k (shaft orders)
    position: np.ndarray  # (n,) int, index into the shaft's line set
    own: np.ndarray | None = None  # (n,) bool: the line's harmonic is this gear's alone (no other gear's carrier)


class AbstractModulation(abc.ABC):
    """A cause's modulation of one gear's mesh excitation: a basis of complex sideband patterns, linear in its
    complex coefficients, for every hypothesis of the cause's discrete choices (the tooth, the window)."""

    cause: str

    @abc.abstractmethod
    def hypotheses(self, teeth: int) -> list[dict]:
        """The discrete choices to try (each a dict reported with the fit)."""

    @abc.abstractmethod
    def basis(self, lines: FamilyLines, teeth: int, hypothesis: dict) -> np.ndarray:
        """(P, n) complex: M_k(m) of each of the P basis patterns at the family's lines."""

    @abc.abstractmethod
    def parameters(self, coefficients: np.ndarray, teeth: int, base_radius: float, hypothesis: dict) -> dict:
        """The cause's physical parameters from the fitted complex coefficients (P,)."""


class EccentricityModulation(AbstractModulation):
    """Amplitude (u_k) and engagement-time phase modulation (m·v_k) at sidebands k = ±1, ±2."""

    cause = "gear_eccentricity"
    sidebands = (-2, -1, 1, 2)

    def hypotheses(self, teeth):
        return [{}]

    def basis(self, lines, teeth, hypothesis):
        rows = []
        for k in self.sidebands:
            on = (lines.sideband == k).astype(float)
            rows += [on, 1j * lines.harmonic * on]
        return np.asarray(rows, complex)

    def parameters(self, coefficients, teeth, base_radius, hypothesis):
        c = np.asarray(coefficients).reshape(len(self.sidebands), 2)
        first = [i for i, k in enumerate(self.sidebands) if abs(k) == 1]
        pm = float(sum(abs(c[i, 1]) for i in first))  # engagement-time (phase) index per harmonic, rad
        am = float(sum(abs(c[i, 0]) for i in first))
        return {"amplitude": base_radius * pm / teeth, "phase_index": pm, "amplitude_modulation": am}


@dataclasses.dataclass(frozen=True)
class LocalDamageModulation(AbstractModulation):
    """A window over one tooth's engagement; ``width_pitches`` its ±2σ width in tooth pitches (a function of the
    contact ratio ε), ``cause`` the kind of damage that changes the excitation over that part of the engagement."""

    cause: str
    width_pitches: float

    def hypotheses(self, teeth):
        return [{"tooth": j} for j in range(teeth)]

    def _sigma(self, teeth):
        return 0.5 * max(self.width_pitches, 0.25) * 2 * np.pi / teeth

    def basis(self, lines, teeth, hypothesis):
        s = self._sigma(teeth)
        k = lines.sideband.astype(float)
        theta = 2 * np.pi * hypothesis["tooth"] / teeth
        return (s / np.sqrt(2 * np.pi) * np.exp(-0.5 * (k * s) ** 2) * np.exp(-1j * k * theta))[None, :]

    def parameters(self, coefficients, teeth, base_radius, hypothesis):
        d = complex(np.asarray(coefficients)[0])
        return {"depth": abs(d), "width_pitches": float(self.width_pitches)}


def local_damage_modulations(contact_ratio: float) -> tuple[LocalDamageModulation, ...]:
    """The local-damage causes for a gear of transverse contact ratio ε: crack and breakage over the whole
    engagement (told apart by depth, see :data:`BREAKAGE_DEPTH`), chip over the tip's double-contact zone, pitting
    over the single-contact zone."""
    e = float(contact_ratio)
    return (LocalDamageModulation("tooth_crack", e), LocalDamageModulation("tooth_chip", max(e - 1.0, 0.25)),
            LocalDamageModulation("tooth_pitting", max(2.0 - e, 0.25)))


# A window whose relative change of the excitation exceeds this is a tooth that no longer carries its share of the
# load over its engagement: reported as tooth_breakage rather than tooth_crack.
BREAKAGE_DEPTH = 0.5
