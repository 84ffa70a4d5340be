"""When the sim node ticks (no ROS): the realtime schedule and fast mode's pace behind the monitor.

Times here are ``time.monotonic()`` seconds of wall time unless said otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field


def paced_lead(max_lead: float, rate: float, history_depth: int) -> float:
    """The lead (s of sim time) fast mode keeps to at ``rate`` ticks a second: ``max_lead``, or less where that is
    more ticks than half the tick topics' ``history_depth`` (a monitor that trails by the whole lead then still
    finds every state it has not taken in its writer's history); 0 (run free) stays 0."""
    return min(max_lead, (history_depth // 2) / rate)


@dataclass
class RealtimeSchedule:
    """Tick k is due at ``start + k * period``: a late tick is caught up, never shifting later ones."""

    period: float  # s of wall time per tick (1 / (rate * real_time_factor))
    start: float  # s
    ticks: int = 0  # ticks scheduled so far

    def next_due(self) -> float:
        """Schedule the next tick; returns when it is due."""
        self.ticks += 1
        return self.start + self.ticks * self.period

    def missed(self, due: float, now: float) -> int:
        """Ticks that fell due while the one due at ``due`` waited until ``now`` (they are scheduled too)."""
        behind = max(int((now - due) / self.period), 0)
        self.ticks += behind
        return behind

    def rebase(self, period: float, now: float) -> None:
        """Restart the schedule from ``now`` with a new period (the real-time factor changed)."""
        self.period, self.start, self.ticks = period, now, 0


@dataclass
class MonitorPace:
    """Fast mode keeps within ``lead`` s of sim time of the last state the monitor has judged (the stamp of its
    indication); a monitor silent for ``patience`` s of wall time is taken as gone, and the sim runs free."""

    lead: float  # s of sim time; 0 = always run free
    patience: float  # s of wall time
    _heard: tuple[float, float] | None = field(default=None, init=False)  # (judged stamp s, arrival s)
    following: bool = field(default=True, init=False)  # False while running free of a silent monitor

    def heard(self, judged: float, now: float) -> None:
        """The monitor has judged the states up to sim time ``judged`` (s), as of ``now``."""
        self._heard = (judged, now)

    @property
    def judged(self) -> float | None:
        """Sim time (s) of the last state the monitor has judged, as last heard (None before it has spoken)."""
        return None if self._heard is None else self._heard[0]

    def must_wait(self, sim_time: float, now: float) -> tuple[bool, bool]:
        """Whether the sim at ``sim_time`` must wait for the monitor, and whether ``following`` just changed.

        Never waits before the monitor has spoken, after it fell silent, or when ``lead`` is 0."""
        if self._heard is None or self.lead <= 0.0:
            return False, False
        judged, arrival = self._heard
        following = now - arrival < self.patience
        changed, self.following = following != self.following, following
        return following and sim_time - judged > self.lead, changed
