"""Fits: per incidence (least_squares with robust loss and covariance), the two-stage
model, energy / Abbe / negativity checks of a fitted model, synthetic data to test them on.

    fit_incidence(inc, model)       one incidence and side            per_incidence.py
    fit_run(run, model)             every incidence + two-stage model  run_fit.py
    RunFit.write_json(path)         fit.json;  read_fit_json(path)
"""
from .per_incidence import IncidenceFit, fit_incidence
from .run_fit import FitFailure, RunFit, fit_run, read_fit_json

__all__ = ["IncidenceFit", "fit_incidence", "RunFit", "FitFailure", "fit_run", "read_fit_json"]
