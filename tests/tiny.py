"""A tiny override of the demo plant shared by the run tests (one compiled grid for all)."""
TINY = {
    "numerics.cell_size": "2 cm",
    "numerics.n_parcels": 2000,
    "numerics.end_time": "0.3 s",
    "numerics.averaging_start": "0.1 s",
    "numerics.output_interval": "0.05 s",
    "numerics.checkpoint_interval": "0.1 s",
}


def tiny_sets() -> list[str]:
    out = []
    for k, v in TINY.items():
        out += ["--set", f"{k}={v}"]
    return out


def tiny_scene():
    import reactor_designer as rd
    return rd.build_scene(rd.load_plant("demo", TINY))
