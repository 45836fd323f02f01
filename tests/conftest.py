import os

# Under pytest-xdist (README's test command runs 2 workers) each worker gets a single-threaded XLA CPU runtime: two
# processes with a thread pool per core each oversubscribe the cores (half the CPU time went to the kernel).
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_cpu_multi_thread_eigen=false "
                               "intra_op_parallelism_threads=1").strip()
# XLA's LLVM optimisation passes (IEEE semantics unchanged either way: XLA's fast-math stays off). The default tier
# (README's command: addopts' `-m 'not slow'`) is compile-bound, since its long runtime-bound tests are in the slow
# tier, so it compiles without them (`--xla_backend_optimization_level=0`, set in pytest_configure, before the first
# jax computation of the process); the slow tier keeps them (its end-to-end runs are runtime-bound: the
# differentiable-layer example 115 s -> 240 s at O0). JGEAR_TEST_XLA_O0=1 forces O0 on every tier, =0 turns it off.
_O0 = " --xla_backend_optimization_level=0"


def pytest_configure(config):
    force = os.environ.get("JGEAR_TEST_XLA_O0")
    default_tier = (getattr(config.option, "markexpr", "") or "").strip() == "not slow"
    if force == "1" or (force != "0" and default_tier):
        os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + _O0).strip()


import jax
import pytest
from pairs import make_pair_23_84

jax.config.update("jax_numpy_rank_promotion", "allow")


@pytest.fixture(scope="session")
def pair_23_84():
    """The 23/84 pair (:func:`make_pair_23_84`), one for the whole session (a GearPair is immutable)."""
    return make_pair_23_84()


# pytest-xdist (--dist loadfile) hands out files in collection order: the longest files first, so that no long file
# starts last and leaves one worker idle at the end (longest-processing-time-first). Seconds, measured on 2 cores.
LONGEST_FIRST = ("test_example_crack_depth.py", "test_cli.py", "test_sweep.py", "test_example_fault_learning.py",
                 "test_faults.py", "test_trains.py", "test_discovery.py", "test_solving.py", "test_dynamics.py",
                 "test_examples.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the order within a file is kept
