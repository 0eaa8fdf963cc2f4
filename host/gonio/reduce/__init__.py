"""Reduction: raw samples to BRTF with sigmas (DESIGN.md 5, REFERENCE.md 2).

dark per gain stage -> currents -> division by R(t)/R0 -> lag compensation ->
directions from the latched positions -> BRTF by eq. 3.3 with Sigma from the
reference beam -> repeated directions merged -> sigma per point from a noise model
calibrated on the run -> tau_dh +- sigma (gonio.sphere)."""
