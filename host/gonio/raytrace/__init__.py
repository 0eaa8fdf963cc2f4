"""Ray tracing of light-guiding profiles: BRTFs computed, not measured (issue 22).

profile.py reads a translation-invariant profile (JSON, docs/models.md "Ray-traced
profiles"); tracer.py traces rays through it, vectorised in numpy; bins.py turns the
exiting rays into a BRTF on direction bins with sigmas from the ray counts; run.py runs a
list of incidences and writes pab-opto files plus a JSON summary (`gonio raytrace`).
"""
