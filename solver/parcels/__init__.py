"""Parcels: structure-of-arrays storage, initial seeding, periodic sort by cell."""
from .store import ParcelStore  # noqa: F401
from .seeding import seed_initial_beds  # noqa: F401
