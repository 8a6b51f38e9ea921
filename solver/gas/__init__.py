"""Gas phase on the staggered grid: fields, momentum predictor, pressure equation."""
from .fields import GasFields  # noqa: F401
from .solver import GasSolver  # noqa: F401
