"""The base of every plant-schema model: unknown keys are errors."""
from pydantic import BaseModel, ConfigDict

__all__ = ["Base"]


class Base(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_default=False, populate_by_name=True)
