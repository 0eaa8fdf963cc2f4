"""BSDF data made from the measured data themselves (no model).

    interpolate_theta_in(theta, values, sigmas, theta_query)   theta_in.py
        the one rule between measured incidences for hemispherical values
        (tau_dh, rho_dh) and per-incidence scalars: PCHIP in 1 - cos(theta_in), so
        even in theta_in at normal incidence and monotone-preserving, its interpolation error estimated and added
        in quadrature to the propagated data sigmas; honest extrapolation beyond the
        last measured incidence (optionally anchored at 90 deg)
    MeasuredBSDF(reduced_run).hemispherical(component, theta_in, phi_in)   measured.py
    write_run_tensor_tree(run, "tt.xml")                                  tensor_tree.py
        variable-resolution tensor trees (rank 3 or 4) from a MeasuredBSDF, reduced by
        Radiance's rttree_reduce within a flux tolerance (`--format ttree-data`)

Kept import-light: import the submodules themselves.
"""
