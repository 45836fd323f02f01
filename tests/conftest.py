import math
import os

# Under pytest-xdist (README's test command runs 2 workers) each worker gets a single-threaded XLA CPU runtime: two
# processes with a thread pool per core each oversubscribe the cores (half the CPU time went to the kernel).
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_cpu_multi_thread_eigen=false "
                               "intra_op_parallelism_threads=1").strip()

import jax  # noqa: E402
import pytest  # noqa: E402

import jgear  # noqa: F401  (float64)

jax.config.update("jax_numpy_rank_promotion", "allow")


@pytest.fixture
def pair_23_84():
    return jgear.GearPair((23, 84), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.008, 0.030))
