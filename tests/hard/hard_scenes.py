"""The hard scenes of the stress suite (issue 15), one plant file each in ``plants/``.

Every scene runs under every solids model of ``solver.solids.MODELS`` that it is meant for and
whose effects are registered (``solver.effects.REGISTRY``), so a model or an effect that lands
later joins the suite without new test code. Most scenes are the tiny demo's grid and parcel
store (2 cm cells, 5 x 5 x 15, 2450 parcels) with one thing made hard, so they share its
compiled kernels; the dense inflow, the tall vessel and the hot scenes compile their own once
(then cached).
"""
from dataclasses import dataclass, field
from pathlib import Path

PLANTS = Path(__file__).resolve().parent / "plants"


@dataclass(frozen=True)
class HardScene:
    number: int                  # the numbering
    plant: str                   # file stem in plants/
    fact: str                    # what makes it hard
    settle_s: float = 0.1        # the 99.9th-percentile criterion holds from here on
    models: tuple | None = None  # the solids models it is for (None: every one)
    overrides: dict = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return PLANTS / f"{self.plant}.yaml"

    @property
    def id(self) -> str:
        tail = "-".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in self.overrides.items())
        return f"{self.number}-{self.plant}" + (f"-{tail}" if tail else "")


COLLISION_MODELS = ("cghs", "dem")

SCENES = (
    HardScene(1, "overpacked", "a bed packed above close pack at the start"),
    HardScene(2, "jet", "a 50 m/s jet into a dense bed"),
    HardScene(3, "cell_sized_parcels", "parcels as large as a cell, about one per cell"),
    HardScene(4, "startup", "a defluidized bed with the full flow switched on at t = 0"),
    HardScene(5, "collapse", "the gas flow switched off at once under a fluidized bed", settle_s=0.1),
    HardScene(6, "near_empty", "a handful of parcels in the vessel"),
    HardScene(6, "full", "a vessel filled to the top"),
    HardScene(7, "fine_powder", "10 um powder in 2 cm cells: stiff drag at the largest dt"),
    HardScene(8, "dense_inflow", "a solids inflow of voidage 0.4 at 500 kg/(m^2 s)"),
    HardScene(9, "hot_coke_burn", "coke burning at 1100 K with excess O2"),
    HardScene(9, "cold_gas_hot_solids", "air at 300 K into a bed at 1000 K"),
    HardScene(10, "tall", "a vessel of aspect 20, outlet below atmospheric"),
    HardScene(11, "wide_sizes", "sizes from 50 um to 1 mm in one bed (d_max / d_min = 20)"),
    *(HardScene(12, "restitution_friction", f"restitution {e:g}, friction {mu:g}", models=COLLISION_MODELS,
                overrides={"materials.glass_beads.restitution": e, "materials.glass_beads.friction": mu})
      for e, mu in ((1.0, 0.3), (0.01, 0.3), (0.9, 0.0), (0.9, 1.0))),
)
