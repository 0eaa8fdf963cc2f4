"""Fits: per incidence (least_squares with robust loss and covariance), the two-stage
model, energy and Abbe checks of a fitted model, and synthetic data to test them on."""
