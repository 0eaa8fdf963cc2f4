"""Runs plans on the controller and streams the samples into the raw file."""

from .executor import ExecutedSweep, Executor  # noqa: F401
