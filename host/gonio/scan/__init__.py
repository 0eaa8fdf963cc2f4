"""Scan plans (pure data: lists of sweeps) and the strategies that make them.
A plan can be printed, costed in rig time without a rig, saved and replayed;
the executor (gonio.execute) runs it."""

from .plan import Cost, Plan, PlanError, Sweep, estimate_cost, validate  # noqa: F401
