"""Time stepping of the free-fall system with a stiff solver, in chunks, with the down-lock event.

:class:`Simulation` wraps one solver that steps on its own error control with no end time: by default the
compiled Radau IIA of :mod:`freefall_sim.model.radau` (the chamber pressures are stiff), or one of scipy's
``OdeSolver`` classes on the same compiled right-hand side (for comparisons). :meth:`Simulation.advance_to`
only *reads* the solution at the requested time from the solver's dense output, so where a caller stops (every
10 ms tick of the ROS node, or once at the end offline) never changes the steps taken: results are independent
of chunk size. An input
(release, flight condition, fault, temperature) restarts the solver at the instant it is applied, which is
the same instant for every caller that applies it at the same time.

Before the free-fall handle is pulled the circuit is not connected (the free-fall valve isolates the gear
actuators): the rig is static, held at rest at the reservoir pressure, and nothing is integrated. The first
release starts the integration from that state, and the solver's time is counted from that release (its
*epoch*): a release at any sim time then gives bit for bit the extension a release at t = 0 gives, in
particular the offline ``freefall simulate``.

Down-lock: when a gear's angle crosses 89 deg inside a step, the crossing is located on the step's
interpolant; the gear's kinetic energy just before the lock is recorded, the gear is set at pi/2 at rest
(paper, Section 3) and the solver restarts from that instant. Peak angular velocity and chamber pressure are
read from each step's interpolant at PEAK_SAMPLES points, up to a lock inside the step and not beyond it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from freefall_common.flight import FlightCondition
from freefall_common.gears import GEAR_IDS
from freefall_sim.model.radau import JacobianStructure, RadauSolver, grouped_jacobian
from freefall_sim.model.system import (
    ANGLE,
    ENERGY_STATES,
    EXT,
    GEAR_SIZE,
    MANIFOLD,
    OMEGA,
    Q_EXT,
    Q_RET,
    Q_RETURN,
    RET,
    STATE_SIZE,
    FreefallSystem,
    GearFaults,
    GearOutputs,
    Phase,
    moving_gear_peaks,
    rig_rhs,
)

if TYPE_CHECKING:
    from scipy.integrate import OdeSolver

Interpolant = Callable[[float], np.ndarray]  # a solver step's dense output: t (s) -> state
# method -> its scipy.integrate class, imported only when one is asked for (scipy.integrate costs ~0.3 s)
SCIPY_METHODS = {"scipy-Radau": "Radau", "BDF": "BDF", "LSODA": "LSODA", "RK45": "RK45"}
METHODS = ("Radau", *SCIPY_METHODS)  # "Radau": the compiled Radau IIA
LOCK_TIME_TOLERANCE = 1e-12  # s, of a down-lock's instant located inside a step
DEFAULT_RTOL = 1e-3
DEFAULT_METHOD = "Radau"  # L-stable: steps over the lightly damped line modes once they have rung down
PEAK_SAMPLES = 8  # points of each step's interpolant at which the peaks are read (besides its start)


class SolverError(RuntimeError):
    """The integrator could not continue (the message says why)."""


@dataclass(frozen=True)
class LockEvent:
    """One gear reaching its down-lock."""

    gear_id: str
    release_time: float  # s
    lock_time: float  # s
    extension_time: float  # s, release to down-lock (in the solver's own time, not lock_time - release_time)
    kinetic_energy_at_lock: float  # J, just before the lock
    angular_velocity_at_lock: float  # rad/s


@dataclass
class GearHistory:
    """What one gear did since its release (handle pulled, even if its uplock jammed): peaks and the energy
    audit at its lock."""

    release_time: float | None = None  # s, sim time of the release
    release_tau: float = 0.0  # s, the same in the solver's time (since the epoch)
    lock: LockEvent | None = None
    peak_angular_velocity: float = 0.0  # rad/s
    peak_pressure: float = 0.0  # Pa abs, highest chamber pressure
    audit: dict[str, float] | None = None  # energy terms at the lock (J)


def _margin_at(margin: Callable[[np.ndarray, int], float], interpolant: Interpolant, index: int, t: float) -> float:
    return margin(interpolant(t), index)


def crossing(f: Callable[[float], float], a: float, b: float, tolerance: float = LOCK_TIME_TOLERANCE) -> float:
    """Where ``f`` crosses zero in [a, b], given f(a) > 0 >= f(b), to ``tolerance`` (regula falsi, Illinois
    variant: the bracket always holds the crossing and shrinks superlinearly for a smooth ``f``)."""
    fa, fb = f(a), f(b)
    side = 0
    for _ in range(200):
        if fb == 0.0 or b - a <= tolerance:
            break
        x = (a * fb - b * fa) / (fb - fa)
        x = min(max(x, a + 0.5 * tolerance), b - 0.5 * tolerance)  # a point strictly inside, however flat f is
        fx = f(x)
        if fx > 0.0:
            a, fa = x, fx
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            b, fb = x, fx
            if side == -1:
                fa *= 0.5
            side = -1
    return b


def absolute_tolerances(scale: float = 1.0) -> np.ndarray:
    """Absolute tolerance per state component, in each state's own units (times ``scale``).

    Chosen with DEFAULT_RTOL so that extension times, lock energies and peak pressures move by less than
    0.05 % when both are tightened tenfold (tests check 0.5 %); the chamber and line states are allowed more
    absolute slack than the gear's motion, whose error is what a lock time and energy integrate.
    """
    per_gear = np.empty(GEAR_SIZE)
    per_gear[[ANGLE, OMEGA]] = 1e-6  # rad, rad/s
    # m^3 stored: 1.9 bar in a litre of chamber at 1.9 GPa, the order of a gear pressure transducer's accuracy
    # (0.5 % of a 345 bar range is 1.7 bar); 1e-10 gave the same results (within 0.03 %) in 60 % more steps,
    # spent on the return line's ringing after the nose gear locks. The manifold's stored volume likewise.
    per_gear[[EXT, RET]] = 1e-9
    per_gear[[Q_EXT, Q_RET]] = 1e-6  # m^3/s: 0.06 l/min
    per_gear[list(ENERGY_STATES.values())] = 1e-2  # J
    atol = np.empty(STATE_SIZE)
    atol[:MANIFOLD] = np.tile(per_gear, len(GEAR_IDS))
    atol[MANIFOLD] = 1e-9
    atol[Q_RETURN] = 1e-6
    return atol * scale


@functools.cache
def jacobian_structure(hydraulics: bool, refill: tuple[bool, ...]) -> JacobianStructure:
    """Where rig_rhs's Jacobian is nonzero, for a rig with or without ``hydraulics`` and with a refill valve on
    the gears ``refill`` says (in GEAR_IDS order).

    A gear's derivatives read its own mechanical and hydraulic states and the manifold pressure. The manifold's
    volume balance takes each line flow in with weight 1: those entries are constants (0 without hydraulics,
    when nothing flows), not differenced, so that one perturbation moves the same state of every gear; it reads
    its own stored volume and the return flow, and, through a gear's refill valve, that gear's extend chamber
    pressure (its stored volume and, by the chamber's size, its angle). No derivative reads the energy
    quadratures.
    """
    differenced = np.zeros((STATE_SIZE, STATE_SIZE), dtype=bool)
    linear = np.zeros((STATE_SIZE, STATE_SIZE))
    physical = [ANGLE, OMEGA, EXT, RET, Q_EXT, Q_RET]
    for i, has_refill in enumerate(refill):
        b = i * GEAR_SIZE
        differenced[b : b + GEAR_SIZE, [b + k for k in physical]] = True
        differenced[b : b + GEAR_SIZE, MANIFOLD] = True
        linear[MANIFOLD, [b + Q_EXT, b + Q_RET]] = 1.0 if hydraulics else 0.0
        if has_refill:
            differenced[MANIFOLD, [b + ANGLE, b + EXT]] = True
    differenced[MANIFOLD:, MANIFOLD:] = True
    return JacobianStructure(differenced, linear)


def typical_magnitudes() -> np.ndarray:
    """Magnitude of each state at which a perturbation is sized when the state itself is near zero."""
    per_gear = np.empty(GEAR_SIZE)
    per_gear[[ANGLE, OMEGA]] = 1.0, 0.1  # rad, rad/s
    per_gear[[EXT, RET]] = 1e-8  # m^3 stored: ~10 kPa in a litre
    per_gear[[Q_EXT, Q_RET]] = 1e-4  # m^3/s: 6 l/min
    per_gear[list(ENERGY_STATES.values())] = 1.0  # J (never perturbed)
    typical = np.empty(STATE_SIZE)
    typical[:MANIFOLD] = np.tile(per_gear, len(GEAR_IDS))
    typical[MANIFOLD], typical[Q_RETURN] = 1e-8, 1e-4
    return typical


TYPICAL_MAGNITUDES = typical_magnitudes()


class Simulation:
    """The rig's physics advanced in time; inputs take effect at the current time.

    ``t`` is sim time (s). While the rig is static (no handle pulled since the start or the last reset) time
    passes and nothing moves; from the first release on, the solver integrates in its own time ``tau``, counted
    from that release (``t = epoch + tau``)."""

    def __init__(
        self,
        system: FreefallSystem,
        *,
        method: str = DEFAULT_METHOD,
        rtol: float = DEFAULT_RTOL,
        atol_scale: float = 1.0,
        start_time: float = 0.0,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"method {method!r}: choose one of {', '.join(METHODS)}")
        self.system = system
        self.method = method
        self.rtol = rtol
        self.atol = absolute_tolerances(atol_scale)
        self.t = start_time  # s, sim time
        self.y = system.initial_state()
        self.histories = [GearHistory() for _ in GEAR_IDS]
        self.steps = 0  # accepted solver steps (statistics)
        self.live = False  # False while static: no handle pulled since the start or the last reset
        self._epoch = start_time  # s: sim time of the first release (tau = t - epoch)
        self._tau = 0.0  # s, the solver's time of y
        self._peaks = np.zeros((len(GEAR_IDS), 2))  # per gear: peak |omega| (rad/s), peak pressure (Pa)
        self._constants: np.ndarray | None = None  # system.pack() of the inputs and phases in force
        self._solver: RadauSolver | OdeSolver | None = None
        self._segment: tuple[float, float, Interpolant] | None = None  # tau_old, tau_new, dense output of last step
        self._pending: tuple[float, int] | None = None  # (tau, gear index) of a lock inside that step

    # ----- inputs ---------------------------------------------------------------------------------
    def released(self, gear_id: str) -> bool:
        """Whether the handle was pulled for ``gear_id`` since the start or the last reset."""
        return self.histories[GEAR_IDS.index(gear_id)].release_time is not None

    def release(self, gear_ids: Sequence[str] = GEAR_IDS) -> list[str]:
        """Pull the free-fall handle for ``gear_ids`` now (those not yet released); returns those whose uplock
        opened (a jammed uplock keeps its gear stowed: released, but not falling)."""
        pulled = [g for g in gear_ids if not self.released(g)]
        if not pulled:
            return []
        if not self.live:  # the free-fall valve connects the circuit: integration starts here
            self.live, self._epoch, self._tau = True, self.t, 0.0
            self.y = self.system.initial_state()
        falling = []
        for gear_id in pulled:
            index = GEAR_IDS.index(gear_id)
            gear = self.system.gears[index]
            self.histories[index] = GearHistory(release_time=self.t, release_tau=self._tau)
            self._peaks[index] = 0.0
            if not gear.faults.uplock_jammed:
                gear.phase = Phase.IN_TRANSIT
                falling.append(gear_id)
        self._restart()
        return falling

    def set_flight_condition(self, flight: FlightCondition) -> None:
        """Change the flight condition from now on."""
        self.system.set_flight_condition(flight)
        self._restart()

    def set_fluid_temperature(self, temperature: float) -> None:
        """Change the fluid temperature (degC) from now on."""
        self.system.set_fluid_temperature(temperature)
        self._restart()

    def set_faults(self, gear_id: str, faults: GearFaults) -> None:
        """Replace one gear's faults from now on."""
        self.system.gears[GEAR_IDS.index(gear_id)].faults = faults
        self.system.apply_faults()
        self._restart()

    def set_reservoir_pressure_fraction(self, fraction: float) -> None:
        """Reservoir pressurisation kept (0..1) from now on."""
        self.system.set_reservoir_pressure_fraction(fraction)
        self._restart()

    def reset(self) -> None:
        """All gears back to up-locked at rest, every fault cleared, hydraulics at reservoir pressure: static."""
        for index, gear in enumerate(self.system.gears):
            gear.faults = GearFaults()
            self.histories[index] = GearHistory()
        self.system.reservoir_pressure_fraction = 1.0
        self.system.set_flight_condition(self.system.flight)
        self.system.apply_faults()
        self.live, self._epoch, self._tau = False, self.t, 0.0
        self._restart()

    # ----- time -----------------------------------------------------------------------------------
    def advance_to(self, t_end: float, until_locked: Sequence[str] = ()) -> list[LockEvent]:
        """Integrate to ``t_end`` (s), or only until every gear of ``until_locked`` is down-locked (then the
        time is that last lock's); returns the down-locks that happened on the way."""
        if t_end < self.t:
            raise ValueError(f"cannot go back in time from {self.t} to {t_end}")
        if not self.live:
            self.t = self._epoch = t_end
            return []
        tau_end = t_end - self._epoch
        events = []
        waiting = [GEAR_IDS.index(g) for g in until_locked]
        while True:
            if self._pending is not None and self._pending[0] <= tau_end:
                events.append(self._lock(*self._pending))
                if waiting and all(self.system.gears[i].phase is Phase.DOWNLOCKED for i in waiting):
                    return events
                continue
            if self._segment is not None and self._segment[1] >= tau_end:
                if tau_end > self._tau:
                    self.y = self._segment[2](tau_end)
                    self._tau, self.t = tau_end, t_end
                return events
            self._step(tau_end)

    def outputs(self) -> list[GearOutputs]:
        """Observable state of every gear now (in gear order)."""
        return self.system.outputs(self.y, self._packed())

    def constants(self) -> np.ndarray:
        """The constants array (FreefallSystem.pack) of the inputs and phases in force: rig_rhs's ``c``."""
        return self._packed()

    def _packed(self) -> np.ndarray:
        if self._constants is None:
            self._constants = self.system.pack()
        return self._constants

    def _restart(self) -> None:
        self._constants = None  # an input or a phase changed
        self._solver = None
        self._segment = None
        self._pending = None
        if not self.live:  # a static rig rests at the reservoir pressure of the inputs in force
            self.y = self.system.initial_state()

    def _new_solver(self) -> RadauSolver | OdeSolver:
        constants = self._packed()
        system = self.system
        structure = jacobian_structure(system.hydraulics, tuple(gear.refill.diameter > 0.0 for gear in system.gears))
        if self.method == "Radau":
            return RadauSolver(constants, self._tau, self.y, self.rtol, self.atol, structure, TYPICAL_MAGNITUDES)

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            return rig_rhs(t, y, constants)

        import scipy.integrate

        options = {"rtol": self.rtol, "atol": self.atol}
        if self.method in ("BDF", "scipy-Radau"):

            def jac(t: float, y: np.ndarray) -> np.ndarray:
                return grouped_jacobian(
                    t, y, constants, structure.group_of, structure.groups, structure.differenced, structure.linear,
                    TYPICAL_MAGNITUDES,
                )  # fmt: skip

            options["jac"] = jac
        return getattr(scipy.integrate, SCIPY_METHODS[self.method])(fun, self._tau, self.y, np.inf, **options)

    def _step(self, tau_end: float) -> None:
        """Step towards ``tau_end``: the compiled Radau steps until a step ends there or reaches a down-lock
        (raising the peaks on the way), scipy's solvers one step at a time; the last step becomes the segment."""
        if self._solver is None:
            self._solver = self._new_solver()
        solver = self._solver
        if isinstance(solver, RadauSolver):
            steps, reached, message = solver.advance(tau_end, PEAK_SAMPLES, self._peaks)
        else:
            steps, reached, message = 1, True, solver.step()
        self.steps += steps
        if solver.status == "failed":
            raise SolverError(f"{self.method} failed at t = {self._epoch + solver.t:.6f} s: {message}")
        tau_old = solver.t_old
        interpolant = solver.dense_output()
        self._segment = (tau_old, solver.t, interpolant)
        self._pending = self._find_lock(tau_old, solver.t, interpolant) if reached else None
        if reached:  # this step's peaks: up to the lock inside it, if any
            tau_end = solver.t if self._pending is None else self._pending[0]
            self._track_peaks(solver, tau_old, tau_end, interpolant)
        for index, gear in enumerate(self.system.gears):
            if gear.phase is Phase.IN_TRANSIT:
                history = self.histories[index]
                history.peak_angular_velocity = float(self._peaks[index, 0])
                history.peak_pressure = float(self._peaks[index, 1])

    def _find_lock(self, t_old: float, t_new: float, interpolant: Interpolant) -> tuple[float, int] | None:
        earliest = None
        margin = self.system.lock_margin
        y_new = y_old = None  # the step's ends, each evaluated at most once
        for index, gear in enumerate(self.system.gears):
            if gear.phase is not Phase.IN_TRANSIT:
                continue
            y_new = interpolant(t_new) if y_new is None else y_new
            if margin(y_new, index) > 0.0:
                continue
            y_old = interpolant(t_old) if y_old is None else y_old
            if margin(y_old, index) <= 0.0:
                t_lock = t_old
            else:
                t_lock = crossing(functools.partial(_margin_at, margin, interpolant, index), t_old, t_new)
            if earliest is None or t_lock < earliest[0]:
                earliest = (t_lock, index)
        return earliest

    def _lock(self, tau_lock: float, index: int) -> LockEvent:
        assert self._segment is not None, "a lock is located inside a step"
        y = self._segment[2](tau_lock)
        system = self.system
        gear = system.gears[index]
        history = self.histories[index]
        assert history.release_time is not None, "only a released gear locks"
        b = index * GEAR_SIZE
        omega = float(y[b + OMEGA])
        kinetic = 0.5 * gear.body.moment_of_inertia * omega * omega
        history.audit = self._audit(y, index)
        self._peaks[index, 0] = max(self._peaks[index, 0], abs(omega))
        history.peak_angular_velocity = float(self._peaks[index, 0])
        t_lock = self._epoch + tau_lock
        event = LockEvent(GEAR_IDS[index], history.release_time, t_lock, tau_lock - history.release_tau, kinetic, omega)
        history.lock = event
        system.lock(y, index)
        self.y, self._tau, self.t = y, tau_lock, t_lock
        self._restart()
        return event

    def current_audit(self, index: int) -> dict[str, float]:
        """Energy terms (J) of gear ``index`` since its release, now."""
        return self._audit(self.y, index)

    def _audit(self, y: np.ndarray, index: int) -> dict[str, float]:
        b = index * GEAR_SIZE
        omega = float(y[b + OMEGA])
        audit = {term: float(y[b + state]) for term, state in ENERGY_STATES.items()}
        audit["kinetic_energy"] = 0.5 * self.system.gears[index].body.moment_of_inertia * omega * omega
        return audit

    def _track_peaks(
        self, solver: RadauSolver | OdeSolver, tau_old: float, tau_end: float, interpolant: Interpolant
    ) -> None:
        """Raise each moving gear's peaks to the highest |omega| and chamber pressure of the last step's
        interpolant on [tau_old, tau_end] (the step, or its part up to a lock inside it)."""
        constants = self._packed()
        if isinstance(solver, RadauSolver):
            solver.peaks(tau_end, PEAK_SAMPLES, constants, self._peaks)
        else:
            for k in range(PEAK_SAMPLES + 1):
                moving_gear_peaks(interpolant(tau_old + (tau_end - tau_old) * k / PEAK_SAMPLES), constants, self._peaks)
