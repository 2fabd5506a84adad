"""SpatialVLA baseline: Ego3D position encoding from depth and adaptive action grids fitted to the data."""
