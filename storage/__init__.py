"""Persistence shared by the api and the workers: settings, SQL job records, Zarr artifacts, the queue producer."""
