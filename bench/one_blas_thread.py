"""Imported first by every study: one BLAS thread, as `make bench` exports.  The studies
time single-threaded work on a 2-core machine; run without make, a second BLAS thread
fighting the first makes a cosgauss fit's CPU time 5x (reduction_scaling).
It must come before numpy is imported."""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
