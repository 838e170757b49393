"""The step budget of an adaptive time integration (``max_steps`` of ``simulate``, both models).

:class:`StepBudget` is a terminal ``solve_ivp`` event that fires at the end of step ``max_steps``
when that step is not the last one (t < t_end). solve_ivp evaluates an event once at the start and
once after every step, at increasing t; on the dense output of the step where the event changes
sign it is +1 before the firing time and -1 from it, so the located root is that step's end.
Several solve_ivp segments (the ROM's restarts at the DMT kink) may share one budget. The budget
is not an event of the motion: a run it ends has status -1 and :meth:`StepBudget.message`.
"""

from __future__ import annotations

import math

__all__ = ["StepBudget"]


class StepBudget:
    """Terminal event: the run has taken ``max_steps`` steps before ``t_end``."""

    terminal = True
    direction = -1

    def __init__(self, max_steps, t_end):
        self.max_steps, self.t_end = int(max_steps), float(t_end)
        self.steps = -1  # the first evaluation is the start point
        self.t_last = -math.inf
        self.t_fire = None

    def __call__(self, t, y):
        if self.t_fire is None and t > self.t_last:
            self.t_last = t
            self.steps += 1
            if self.steps >= self.max_steps and t < self.t_end:
                self.t_fire = t
        return 1.0 if self.t_fire is None or t < self.t_fire else -1.0

    def message(self, t, t_end):
        """What ended the run, and how far the budget would have to grow."""
        rate = self.max_steps / t if t > 0 else math.inf
        return (f"the step budget max_steps = {self.max_steps} was used up at t = {t:.6g} of t_end = {t_end:.6g}; at "
                f"that rate the whole run takes about {rate * t_end:.3g} steps; pass a larger max_steps (CLI: "
                "--max-steps) to go on, or a shorter t_end")
