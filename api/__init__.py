"""The HTTP API: validates specs, stores jobs, serves status, progress, artifacts and slices."""
