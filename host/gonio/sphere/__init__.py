"""Sphere numerics of the host: directions, merging, Voronoi solid angles, tau_dh with
its error budget, interpolation and resampling on the sphere."""
