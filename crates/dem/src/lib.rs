//! The soft-sphere DEM engine: particles, contact laws, a deforming periodic box, neighbour search, integration and measures.
