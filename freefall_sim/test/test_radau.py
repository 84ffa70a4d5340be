"""The compiled Radau IIA integrator: its coefficients against the literature, its linear algebra against numpy,
and whole runs against scipy's independent Radau on the same right-hand side."""

import math
import subprocess
import sys

import numpy as np
import pytest

from freefall_common.gears import GEAR_IDS
from freefall_sim.model import load_nominal
from freefall_sim.model.extension import run_extension
from freefall_sim.model.radau import (
    DENSE,
    ERROR_WEIGHTS,
    GAMMA,
    MU_COMPLEX,
    NODES,
    TI,
    T,
    grouped_jacobian,
    lu_factor,
    lu_solve,
)
from freefall_sim.model.simulation import TYPICAL_MAGNITUDES, Simulation, jacobian_structure
from freefall_sim.model.system import FreefallSystem, rig_rhs

pytestmark = pytest.mark.unit

S6 = math.sqrt(6.0)
# Radau IIA, s = 3 (Hairer & Wanner, Solving ODEs II, Table IV.5.6).
BUTCHER = np.array(
    [
        [(88 - 7 * S6) / 360, (296 - 169 * S6) / 1800, (-2 + 3 * S6) / 225],
        [(296 + 169 * S6) / 1800, (88 + 7 * S6) / 360, (-2 - 3 * S6) / 225],
        [(16 - S6) / 36, (16 + S6) / 36, 1 / 9],
    ]
)


def test_transform_diagonalises_the_inverse_butcher_matrix_of_the_literature():
    blocks = np.array([[GAMMA, 0, 0], [0, MU_COMPLEX.real, -MU_COMPLEX.imag], [0, MU_COMPLEX.imag, MU_COMPLEX.real]])
    np.testing.assert_allclose(T @ blocks @ TI, np.linalg.inv(BUTCHER), atol=1e-10)
    np.testing.assert_allclose(NODES, BUTCHER.sum(axis=1), rtol=1e-14)
    eigenvalues = np.sort_complex(np.linalg.eigvals(np.linalg.inv(BUTCHER)))
    np.testing.assert_allclose(eigenvalues, np.sort_complex([GAMMA, MU_COMPLEX, MU_COMPLEX.conjugate()]))


def test_error_weights_and_dense_output_match_the_method():
    # RADAU5's embedded-formula weights (Hairer & Wanner's code, as scipy also uses them)
    np.testing.assert_allclose(ERROR_WEIGHTS, np.array([-13 - 7 * S6, -13 + 7 * S6, -1]) / 3, rtol=1e-12)
    # The dense polynomial through the stages reproduces every stage value at its node.
    stages = np.random.default_rng(3).normal(size=(3, 5))
    poly = (DENSE @ stages).T  # (n, 3)
    for k, c in enumerate(NODES):
        np.testing.assert_allclose(poly @ np.array([c, c * c, c**3]), stages[k], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_lu_solves_like_numpy_including_pivoting(dtype):
    rng = np.random.default_rng(7)
    for n in (2, 4, 35):
        a = rng.normal(size=(n, n)).astype(dtype)
        if dtype is np.complex128:
            a += 1j * rng.normal(size=(n, n))
        a[0, 0] = 0.0  # needs a row swap
        b = rng.normal(size=n).astype(dtype)
        np.testing.assert_allclose(_solved(a, b), np.linalg.solve(a, b), rtol=1e-9, atol=1e-12)


def _solved(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b by the compiled LU."""
    n = a.shape[0]
    lu, pivots, nonzeros, x = a.copy(), np.zeros(n, dtype=np.int64), np.zeros((2, n, n + 1), dtype=np.int64), b.copy()
    lu_factor(lu, pivots, nonzeros)
    lu_solve(lu, pivots, nonzeros, x)
    return x


@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_sparse_lu_keeps_the_fill_in_and_solves_like_numpy(dtype):
    # Sparse as the rig's matrices, with zeros on the diagonal so that pivoting moves rows and the factors
    # fill in where the matrix had zeros: every entry the elimination creates must be kept and used.
    rng = np.random.default_rng(11)
    for n in (3, 20, 35):
        for _ in range(20):
            a = np.where(rng.random((n, n)) < 0.15, rng.normal(size=(n, n)), 0.0).astype(dtype)
            a[np.arange(n), rng.permutation(n)] += 1.0 + rng.random(n)  # nonsingular, pivots off the diagonal
            if dtype is np.complex128:
                a += 1j * np.where(a != 0, rng.normal(size=(n, n)), 0.0)
            b = rng.normal(size=n).astype(dtype)
            np.testing.assert_allclose(_solved(a, b), np.linalg.solve(a, b), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("overrides", [{}, {"fluid.temperature": -40.0}])
def test_compiled_radau_matches_scipys_radau(overrides):
    params = load_nominal().with_values(overrides, "test")
    flight = params.nominal_flight()
    ours = run_extension(params, flight, method="Radau", rtol=1e-6, atol_scale=1e-3)
    scipys = run_extension(params, flight, method="scipy-Radau", rtol=1e-6, atol_scale=1e-3)
    for gear_id, gear in ours.gears.items():
        assert gear.locked
        assert gear.extension_time == pytest.approx(scipys.gears[gear_id].extension_time, rel=2e-5)
        assert gear.kinetic_energy_at_lock == pytest.approx(scipys.gears[gear_id].kinetic_energy_at_lock, rel=1e-4)


REFILL_VALVES = {f"{gear_id}.refill_valve_diameter": 5e-3 for gear_id in GEAR_IDS}


@pytest.mark.parametrize(
    ("overrides", "hydraulics"),
    [({}, True), (REFILL_VALVES, True), ({}, False)],
    ids=["nominal", "refill valves", "no hydraulics"],
)
def test_the_jacobian_structure_holds_every_dependence_and_the_grouped_jacobian_is_the_dense_one(overrides, hydraulics):
    """At states along an extension (falling, and after the nose gear's lock), perturbing one state at a time:
    every derivative that moves is one the structure marks, its constant entries are the true slopes, and the
    grouped Jacobian the integrators use (several states perturbed at once) is the one-at-a-time one."""
    params = load_nominal().with_values(overrides, "test")
    system = FreefallSystem(params, params.nominal_flight(), hydraulics=hydraulics)
    structure = jacobian_structure(hydraulics, tuple(gear.refill.diameter > 0.0 for gear in system.gears))
    marked = structure.differenced | (structure.linear != 0.0)
    constant = structure.linear != 0.0
    assert constant.any() == hydraulics
    sim = Simulation(system)
    sim.release()
    for t in (0.5, 3.0, 6.0, 7.0, 7.5):
        sim.advance_to(t)
        y, c = sim.y.copy(), sim.constants()
        f = rig_rhs(t, y, c)
        dense = np.empty((y.size, y.size))
        for j in range(y.size):
            shifted = y.copy()
            shifted[j] += 1.5e-8 * max(abs(y[j]), TYPICAL_MAGNITUDES[j])
            dense[:, j] = (rig_rhs(t, shifted, c) - f) / (shifted[j] - y[j])
        assert not (dense != 0.0)[~marked].any(), np.argwhere((dense != 0.0) & ~marked)
        np.testing.assert_allclose(dense[constant], structure.linear[constant], rtol=1e-6)
        grouped = grouped_jacobian(
            t, y, c, structure.group_of, structure.groups, structure.differenced, structure.linear,
            TYPICAL_MAGNITUDES,
        )  # fmt: skip
        np.testing.assert_allclose(grouped[~constant], dense[~constant], rtol=1e-6, atol=0.0)


@pytest.mark.parametrize(
    ("f", "a", "b", "root"),
    [
        (lambda t: math.cos(t) - 0.5, 0.0, 2.0, math.pi / 3),  # smooth
        (lambda t: 1e-9 * (0.3 - t), 0.0, 1.0, 0.3),  # nearly flat: the bracket still closes
        (lambda t: (0.7 - t) ** 3, 0.0, 1.0, 0.7),  # a triple root: regula falsi alone would crawl
        (lambda t: 1.0 if t < 0.25 else -1.0, 0.0, 1.0, 0.25),  # a jump
    ],
)
def test_the_lock_crossing_is_found_to_its_tolerance_from_the_lock_side(f, a, b, root):
    from freefall_sim.model.simulation import LOCK_TIME_TOLERANCE, crossing

    found = crossing(f, a, b)
    assert abs(found - root) <= 2 * LOCK_TIME_TOLERANCE
    assert f(found) <= 0.0  # the instant returned is at or past the lock, never short of it


def fresh_process_output(script: str) -> str:
    """What ``script`` prints, run in a new Python process (nothing of the model loaded yet)."""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_a_sim_running_the_compiled_radau_never_imports_scipys_integrators_or_linear_algebra():
    """scipy.integrate costs a third of a second at every node start; only the comparison methods need it.
    The kernels are read from numba's cache without refreshing its compiler (whose BLAS probe imports
    scipy.linalg, 0.2-0.5 s), and a kernel compiled after that still finds what it uses (np.dot, np.vdot)."""
    script = (
        "import sys\n"
        "import freefall_sim.sim_node\n"
        "from freefall_sim.model import load_nominal\n"
        "from freefall_sim.model.extension import run_extension\n"
        "p = load_nominal()\n"
        "assert run_extension(p, p.nominal_flight()).gears['nose_gear'].locked\n"
        "print(sorted(m for m in sys.modules if m.startswith(('scipy.integrate', 'scipy.optimize', 'scipy.linalg'))))\n"
        "import numba, numpy as np\n"
        "a = np.arange(4.0)\n"
        "print(numba.njit(lambda x: np.dot(x, x))(a), numba.njit(lambda x: np.vdot(x, x))(a))\n"
    )
    assert fresh_process_output(script).split("\n")[:2] == ["[]", "14.0 14.0"]


def test_after_the_warm_up_a_sims_ticks_load_no_compiled_kernel():
    """A realtime node calls warm_up() at start so that no tick pays for loading a kernel from numba's cache
    (tens of ms): the ticks of a whole extension, with the outputs the sim publishes, then load none."""
    script = (
        "import sys\n"
        "from numba.core.registry import CPUDispatcher\n"
        "from freefall_sim.model import load_nominal\n"
        "from freefall_sim.model.extension import warm_up\n"
        "from freefall_sim.rig_core import RigCore\n"
        "def loaded():\n"
        "    return {f'{m.__name__}.{k}': len(v.overloads) for m in list(sys.modules.values())\n"
        "            if getattr(m, '__name__', '').startswith('freefall_sim.model')\n"
        "            for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}\n"
        "warm_up()\n"
        "before = loaded()\n"
        "core = RigCore(load_nominal(), 0.01)\n"
        "core.submit(core.validate_release(()))\n"
        "while core.time < 9.0:\n"
        "    core.tick()\n"
        "    core.outputs()\n"
        "after = loaded()\n"
        "print(sorted(k for k in after if after[k] != before.get(k, 0)), sum(after.values()) > 10)\n"
    )
    assert fresh_process_output(script).strip() == "[] True"
