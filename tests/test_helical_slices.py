"""The helical example system with 6 slices: pit edges on slice boundaries (regression).

With 6 slices of the 12 mm face the boundaries sit at 4, 6 and 8 mm, on the edges of the paper's pits (centred at
6 mm, 4 and 8 mm across the face), so a pit covers a slice up to rounding. The stiffness counted such a slice as
touching with a 1-ulp contact width (4.3e-19 m, k = 7.5e-8 N/m) while the friction recomputed the width as exactly 0
and divided the slice load by it (Hertz pressure inf, μ NaN): the vmapped batch of tests/test_helical_dynamics.py
went non-finite at t = 0.030108 s (third engagement of the pitted tooth). Now a width below 1e-9 of the slice is no
contact, decided once (``MeshStiffnessTable.contact_details``) for the stiffness and the friction.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.dynamics import aligned_grid, helical_example_pair, helical_example_system
from jgear.dynamics._fixed_grid import solve_on_grid
from jgear.dynamics._mesh_interface import prepare
from jgear.faults import EllipsoidPit
from jgear.stiffness import MeshStiffness, tabulate
from jgear.stiffness._mesh import NO_CONTACT_FRACTION, remaining_width

FS = 51200.0
SLICES = 6
LENGTHS = (0.0, 4e-3, 8e-3)


def _pit(length):
    """tests/test_helical_dynamics.py's pit: pinion tooth 0, face position 6 mm, ``length`` across the face."""
    return EllipsoidPit("pinion", 0, 2.75e-3, 6e-3, 2e-3, max(length, 4e-3), 3e-4 if length > 0 else 0.0)


@pytest.fixture(scope="module")
def models():
    """The three cases of test_helical_dynamics.py's batch with 6 slices, tabulated under vmap as there."""
    pair = helical_example_pair()
    meshes = [MeshStiffness(pair, n_slices=SLICES, faults=(_pit(L),)) for L in LENGTHS]
    stacked = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *meshes)
    tables = eqx.filter_jit(eqx.filter_vmap(lambda m: tabulate(m, 33)))(stacked)
    return [prepare(helical_example_system(table=jax.tree_util.tree_map(lambda x, i=i: x[i], tables), pair=pair))
            for i in range(3)]


def test_rounding_level_width_is_no_contact():
    w = 2e-3
    assert float(remaining_width(w, w - np.spacing(w))) == 0.0  # 1 ulp left: not touching
    assert float(remaining_width(w, w)) == 0.0
    assert float(remaining_width(w, 1e-3)) == pytest.approx(1e-3, rel=1e-12)
    assert float(remaining_width(w, 0.0)) == w
    assert float(remaining_width(w, w * (1 - 10 * NO_CONTACT_FRACTION))) > 0.0  # a real sliver still touches


def test_stiffness_and_contact_width_agree_while_the_pit_is_in_mesh(models):
    """Wherever the pitted tooth meshes (slices covered up to rounding included), a slice touches (k > 0) exactly
    where it keeps a contact width, never a rounding-level one, and the mesh state with friction is finite."""
    m = models[2]
    table = m.mesh.stiffness
    theta = jnp.linspace(-0.35, 0.35, 4001) + 3 * 2 * np.pi  # pinion tooth 0, third revolution
    k, _, _, left = eqx.filter_jit(lambda tb, th: jax.vmap(tb.contact_details)(th))(table, theta)
    k, left = np.asarray(k), np.asarray(left)
    sw = float(table.slice_width)
    assert np.array_equal(k > 0, left > 0)
    assert np.all((left == 0) | (left > NO_CONTACT_FRACTION * sw))
    assert (left[k > 0] < 0.999 * sw).any()  # the pit is in mesh on this range
    y0 = eqx.filter_jit(lambda m: m.initial_state())(m)
    s = eqx.filter_jit(lambda m, ts, y: jax.vmap(lambda t: m.mesh_state(t, y[:13], y[13:]))(ts))(m, theta / m.speed, y0)
    for name in ("force", "friction", "friction_signed", "pinion_moment", "gear_moment", "coefficient"):
        assert np.isfinite(np.asarray(getattr(s, name))).all(), name


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_six_slice_batch_is_finite(models):
    """The vmapped batch on test_helical_dynamics.py's jump-aligned grid, 30–32.5 ms (with the step at 30.108 ms that
    went non-finite), started from each case's static equilibrium: three revolutions bring the mesh back to its phase
    at t = 0. Every state and channel is finite, and the mean mesh force (8.5 mesh periods) is the static force."""
    transient, n_all = 0.01, 2048
    k0 = int(round((0.03 - transient) * FS))  # the sample at 30 ms
    ts = transient + (k0 + np.arange(129)) / FS
    grid = aligned_grid(ts, FS, 2, models[0].jump_times(transient + n_all / FS), start=ts[0])
    batch = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *models)
    solve = eqx.filter_jit(eqx.filter_vmap(lambda m: solve_on_grid(m, m.initial_state(), grid, diffrax.Tsit5())))
    ys, result = solve(batch)
    assert np.isfinite(np.asarray(ys)).all()
    assert np.all(np.asarray(result) == diffrax.RESULTS.successful._value)
    ts = jnp.asarray(ts)
    for i, m in enumerate(models):
        c = eqx.filter_jit(m.channels)(ts, ys[i])
        for name, v in c.items():
            assert np.isfinite(np.asarray(v)).all(), (i, name)
        assert np.asarray(c["transverse_mesh_force"]).mean() == pytest.approx(float(m.static_force), rel=1e-2), i
        assert 0.005 < np.asarray(c["friction_coefficient"]).mean() < 0.05, i  # μ of the Xu–Kahraman range
