"""Exports: Radiance function file, LBNL/WINDOW Klems BSDF XML, Radiance tensor tree,
pab-opto measurement files (and their import), CSV of reduced points, direction lists."""
