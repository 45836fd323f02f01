"""Measured FRFs of a support: the container, its checks, and the CSV format.

A :class:`MeasuredFRF` holds the 2×2 acceleration FRF matrix A_ij(f) (m/s² per N: response in direction i = x, y
to a force in direction j) at increasing frequencies f > 0 (Hz), a weight per entry (0 where a channel was not
measured) and, where given, the ordinary coherence γ² ∈ [0, 1]. The weight of a measured channel is
√(γ² / (1 − γ²)) (γ² clipped to 0.999), the inverse of the relative standard deviation of an H1 estimate,
σ_|A| / |A| ∝ √((1 − γ²) / γ²) (Bendat & Piersol, *Random Data*, 4th ed., eq. 9.73); 1 without coherence.

CSV format (``write_csv`` writes it, ``read_csv`` reads it)::

    # comment lines start with '#'
    frequency,xx_real,xx_imag,xy_real,xy_imag,yx_real,yx_imag,yy_real,yy_imag,xx_coherence,yy_coherence
    20.0,-1.2e-7,3.4e-9,...

``frequency`` in Hz; ``ij_real``, ``ij_imag`` the real and imaginary parts of A_ij in m/s² per N (e^{jωt}
convention); any subset of the four channels (both parts of each); optional ``ij_coherence`` (γ²) of a channel
that is given (a channel without one, beside channels with one, gets their mean weight). Bad input raises
:class:`~jgear.errors.JGearError` naming the file and what is wrong.

The helpers the file readers share (:func:`assemble`, :func:`check_coherence`, :func:`check_axis`,
:func:`check_support_channels`, :data:`INDEX`, :func:`jgear.io.atomic_write`) live here; :mod:`._uff` (UFF files) and
:mod:`._read` (:func:`read_frf`, the reader by suffix) import them, and this module imports neither.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex, Float

from ..errors import JGearError
from ..io import atomic_write as atomic_write
from ..io import describe_text

CHANNELS = ("xx", "xy", "yx", "yy")
INDEX = {"xx": (0, 0), "xy": (0, 1), "yx": (1, 0), "yy": (1, 1)}
_INDEX = INDEX  # the name ._report imports
_MAX_COHERENCE = 0.999


def coherence_weight(coherence):
    """√(γ² / (1 − γ²)) with γ² clipped to [0, 0.999] (module docstring)."""
    g = jnp.clip(jnp.asarray(coherence, dtype=float), 0.0, _MAX_COHERENCE)
    return jnp.sqrt(g / (1.0 - g))


class MeasuredFRF(eqx.Module):
    """Acceleration FRFs A (F, 2, 2) in m/s²/N at frequencies f (F,) Hz, weights (F, 2, 2) (0: not measured),
    coherence γ² (F, 2, 2) or None, and the ``source`` (file name) that error messages name. For a fit of the
    whole gear model the matrix may be (F, outputs, inputs) of any size (:func:`fit_model_support`).

    ``MeasuredFRF.from_arrays(f, frf)`` builds one from arrays (all four channels, unit weights)."""

    frequency: Float[Array, " F"]
    frf: Complex[Array, "F o i"]
    weight: Float[Array, "F o i"]
    coherence: Float[Array, "F o i"] | None
    source: str = eqx.field(static=True, default="<arrays>")

    @classmethod
    def from_arrays(cls, frequency, frf, coherence=None, channels=CHANNELS, source: str = "<arrays>",
                    min_points: int = 1) -> MeasuredFRF:
        """From f (F,) Hz, A (F, 2, 2) (or (F, o, i), all fitted) and optional γ²; only ``channels`` are fitted.
        Checked (f > 0, increasing, finite data, ≥ ``min_points`` points) when concrete."""
        f = jnp.asarray(frequency, dtype=float)
        a = jnp.asarray(frf, dtype=complex)
        mask = np.zeros(a.shape[1:])
        if a.shape[1:] == (2, 2):
            for ch in channels:
                mask[INDEX[ch]] = 1.0
        else:
            mask[:] = 1.0
        w = jnp.broadcast_to(jnp.asarray(mask), a.shape) if coherence is None else coherence_weight(coherence) * mask
        a = jnp.where(w > 0, a, 0.0)
        out = cls(f, a, w, None if coherence is None else jnp.asarray(coherence, dtype=float), source)
        check_measured(out, min_points)
        return out

    @property
    def channels(self) -> tuple[str, ...]:
        """The measured channels ("xx", ...), where the weight is not all zero (concrete arrays only)."""
        w = np.asarray(self.weight)
        return tuple(ch for ch in CHANNELS if np.any(w[:, INDEX[ch][0], INDEX[ch][1]] > 0))


def check_measured(m: MeasuredFRF, min_points: int = 1) -> None:
    """Raise :class:`JGearError` naming ``m.source`` if the shapes disagree or there are fewer than ``min_points``
    frequencies (always: shapes are static), or, for concrete arrays, if the frequencies are not finite, > 0 and
    increasing or the data hold NaN or infinities."""
    src = m.source
    shapes = [jnp.shape(x) for x in (m.frequency, m.frf, m.weight)]
    if len(shapes[0]) != 1 or len(shapes[1]) != 3 or shapes[1][0] != shapes[0][0] or shapes[2] != shapes[1]:
        raise JGearError(f"{src}: expected frequency (F,) and FRF and weight (F, outputs, inputs), got "
                         f"{', '.join(str(tuple(s)) for s in shapes)}")
    n = shapes[0][0]
    if n < min_points:
        raise JGearError(f"{src}: {n} frequency points, fewer than the {min_points} parameters to fit")
    if any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(m)):
        return
    f, a, w = np.asarray(m.frequency), np.asarray(m.frf), np.asarray(m.weight)
    check_axis(src, f)
    for i in range(a.shape[1]):
        for j in range(a.shape[2]):
            bad = ~np.isfinite(a[:, i, j]) | ~np.isfinite(w[:, i, j])
            if np.any(bad):
                name = CHANNELS[2 * i + j] if a.shape[1:] == (2, 2) else f"({i}, {j})"
                raise JGearError(f"{src}: channel {name} holds NaN or infinite values at {int(bad.sum())} of "
                                 f"{f.size} frequencies (first at {f[np.argmax(bad)]:g} Hz)")
    if not np.any(w > 0):
        raise JGearError(f"{src}: no channel measured (all weights zero)")


def check_axis(src: str, f: np.ndarray) -> None:
    """Frequencies finite, > 0, strictly increasing."""
    if f.size == 0:
        raise JGearError(f"{src}: no frequency points")
    if not np.all(np.isfinite(f)):
        raise JGearError(f"{src}: the frequency axis holds NaN or infinite values")
    if np.any(f <= 0):
        raise JGearError(f"{src}: frequencies must be > 0 Hz (the acceleration FRF model is singular at 0 Hz), "
                         f"got {int(np.sum(f <= 0))} point(s) <= 0, the lowest {f.min():g} Hz")
    if np.any(np.diff(f) <= 0):
        k = int(np.argmax(np.diff(f) <= 0))
        raise JGearError(f"{src}: frequencies must be strictly increasing, got {f[k]:g} then {f[k + 1]:g} Hz")


def write_csv(path: str | Path, measured: MeasuredFRF) -> None:
    """Write the measured channels (and their coherence, if any) in the CSV format of the module docstring."""
    path = Path(path)
    f, a = np.asarray(measured.frequency), np.asarray(measured.frf)
    chans = measured.channels
    cols = {"frequency": f}
    for ch in chans:
        i, j = INDEX[ch]
        cols[f"{ch}_real"], cols[f"{ch}_imag"] = a[:, i, j].real, a[:, i, j].imag
    if measured.coherence is not None:
        g = np.asarray(measured.coherence)
        for ch in chans:
            if np.all(np.isfinite(g[:, INDEX[ch][0], INDEX[ch][1]])):
                cols[f"{ch}_coherence"] = g[:, INDEX[ch][0], INDEX[ch][1]]
    data = np.column_stack(list(cols.values()))

    def write(tmp):
        np.savetxt(tmp, data, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")

    atomic_write(path, write)


def read_csv(path: str | Path, min_points: int = 8) -> MeasuredFRF:
    """Read FRFs in the CSV format of the module docstring; ``min_points``: the fewest frequencies accepted (the
    number of parameters to fit)."""
    path = Path(path)
    src = str(path)
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as e:
        raise JGearError(f"{src}: cannot read the FRF file ({getattr(e, 'strerror', None) or e})") from None
    if not lines:
        raise JGearError(f"{src}: empty CSV file (expected a header frequency,xx_real,xx_imag,...)")
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]]
    known = {"frequency"} | {f"{c}_{p}" for c in CHANNELS for p in ("real", "imag", "coherence")}
    for h in header:
        if h not in known:
            # a name of lowercase words (a misspelled column) is shown; anything else only described
            shown = repr(h) if re.fullmatch(r"[a-z]{1,12}(_[a-z]{1,12}){0,2}", h) else f"({describe_text(h)})"
            raise JGearError(f"{src}: unknown column {shown} in the header (expected frequency and ij_real, ij_imag, "
                             f"ij_coherence with ij in {', '.join(CHANNELS)})")
    if len(set(header)) != len(header):
        raise JGearError(f"{src}: repeated column in the header {header}")
    if "frequency" not in header:
        raise JGearError(f"{src}: missing column 'frequency' (Hz)")
    values = np.empty((len(rows) - 1, len(header)))
    for r, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise JGearError(f"{src}: data row {r + 1} has {len(row)} fields, the header {len(header)}")
        for c, x in enumerate(row):
            try:
                values[r, c] = float(x)
            except ValueError:
                raise JGearError(f"{src}: data row {r + 1}, column {header[c]!r}: "
                                 f"not a number ({describe_text(x)})") from None
    col = {h: values[:, k] for k, h in enumerate(header)}
    f = col["frequency"]
    chans = []
    for ch in CHANNELS:
        parts = [f"{ch}_real" in col, f"{ch}_imag" in col]
        if any(parts) and not all(parts):
            raise JGearError(f"{src}: channel {ch} needs both {ch}_real and {ch}_imag")
        if f"{ch}_coherence" in col and not all(parts):
            raise JGearError(f"{src}: {ch}_coherence given without the channel's {ch}_real and {ch}_imag")
        if all(parts):
            chans.append(ch)
    if not chans:
        raise JGearError(f"{src}: no FRF channel (expected columns such as xx_real, xx_imag)")
    check_axis(src, f)
    a = np.zeros((f.size, 2, 2), complex)
    coh = np.full((f.size, 2, 2), np.nan)
    for ch in chans:
        a[:, INDEX[ch][0], INDEX[ch][1]] = col[f"{ch}_real"] + 1j * col[f"{ch}_imag"]
        if f"{ch}_coherence" in col:
            coh[:, INDEX[ch][0], INDEX[ch][1]] = check_coherence(src, ch, col[f"{ch}_coherence"])
    has_coh = any(f"{ch}_coherence" in col for ch in chans)
    return assemble(src, f, a, coh if has_coh else None, chans, min_points)


def check_coherence(src, ch, g):
    g = np.asarray(g, dtype=float)
    if not np.all(np.isfinite(g)):
        raise JGearError(f"{src}: the coherence of channel {ch} holds NaN or infinite values")
    if np.any((g < 0) | (g > 1 + 1e-9)):
        raise JGearError(f"{src}: the coherence of channel {ch} must lie in [0, 1] (γ²), got {g.min():g} to "
                         f"{g.max():g}")
    return np.minimum(g, 1.0)


def assemble(src, f, a, coherence, chans, min_points) -> MeasuredFRF:
    """Check the data and build the container. ``coherence`` (F, 2, 2) holds NaN for a channel given without one:
    that channel gets the mean weight of the channels with coherence."""
    mask = np.zeros((2, 2))
    for ch in chans:
        mask[INDEX[ch]] = 1.0
    for ch in chans:
        i, j = INDEX[ch]
        bad = ~np.isfinite(a[:, i, j])
        if np.any(bad):
            raise JGearError(f"{src}: channel {ch} holds NaN or infinite values at {int(bad.sum())} of {f.size} "
                             f"frequencies (first at {f[np.argmax(bad)]:g} Hz)")
    if coherence is None:
        w = np.broadcast_to(mask, a.shape)
    else:
        given = np.isfinite(coherence).all(0) & (mask > 0)
        w = np.asarray(coherence_weight(np.nan_to_num(coherence)))
        w = np.where(given, w, w[:, given].mean()) * mask
    m = MeasuredFRF(jnp.asarray(f), jnp.asarray(a), jnp.asarray(w),
                    None if coherence is None else jnp.asarray(coherence), src)
    check_measured(m, min_points)
    return m


def check_support_channels(m: MeasuredFRF) -> None:
    """Raise :class:`JGearError` naming ``m.source`` and the missing channels unless ``m`` holds what the 2×2
    support fit (:func:`~jgear.updating.fit_support`, eight parameters) needs: both direct channels xx and yy, and
    at least one cross channel xy or yx. A direct channel alone does not hold the other direction's dynamics, and
    with no cross channel only the product of the cross terms is seen (negating k_xy, k_yx, c_xy and c_yx together
    leaves A_xx and A_yy unchanged): the fit would return cross terms of either sign."""
    have = m.channels
    missing = [ch for ch in ("xx", "yy") if ch not in have]
    if not ({"xy", "yx"} & set(have)):
        missing.append("xy or yx")
    if missing:
        raise JGearError(f"{m.source}: the support fit needs channels xx, yy and xy or yx; the file holds "
                         f"{', '.join(have) or 'none'}: missing {', '.join(missing)}")
