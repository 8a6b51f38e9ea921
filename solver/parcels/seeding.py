"""Initial beds: parcels on a jittered lattice (or at random) in the vessel's gas cells.

Mass: a bed of solids fraction eps_s between two heights holds eps_s * V * rho_p, V being the
volume of the solver's gas cells in that height range (the stair-step vessel the solver
sees, partial top layer included), so the deposited solids fraction equals eps_s; a bed
given by its mass (``InitialBed.mass_kg``) holds exactly that mass, at the solids fraction
M / (V rho_p). A bed with ``r_inner_m`` fills only the gas cells whose centre lies beyond
that radius from the vertical axis (an annulus at the wall), V counted over those.

Sizes: every parcel carries the same mass M / N, and parcels are split between size classes
in proportion to the classes' mass fractions (largest remainder), so the plant's mass
distribution is reproduced exactly up to one parcel per class. Weights follow:
W = (M / N) / (rho_p pi d^3 / 6). With ``parcel_weight`` given instead of a count, the count
follows from the weight of the mass-mean particle. Classes are shuffled over the lattice.
"""
import math

import numpy as np


def _bed_cells(geometry, z0, z1):
    """Gas cells in [z0, z1] with the fraction of each cell's height inside the range."""
    g = geometry.grid
    zc_lo = g.origin[2] + np.arange(g.shape[2]) * g.cell_size[2]
    frac_z = np.clip((np.minimum(zc_lo + g.cell_size[2], z1) - np.maximum(zc_lo, z0)) / g.cell_size[2], 0.0, 1.0)
    return frac_z


def _columns(geometry, bed) -> np.ndarray:
    """The gas cells of the bed's columns: all, or those beyond ``r_inner_m`` of the axis."""
    fluid = geometry.fluid.astype(bool)
    r_in = getattr(bed, "r_inner_m", None)
    if r_in is None:
        return fluid
    g = geometry.grid
    xc = [g.origin[a] + (np.arange(g.shape[a]) + 0.5) * g.cell_size[a] for a in range(2)]
    r = np.hypot(xc[0][:, None], xc[1][None, :])
    return fluid & (r >= r_in)[:, :, None]


def bed_volume_m3(geometry, bed) -> float:
    frac_z = _bed_cells(geometry, bed.z_bottom_m, bed.z_top_m)
    per_layer = _columns(geometry, bed).sum(axis=(0, 1)) * geometry.grid.cell_volume
    return float((per_layer * frac_z).sum())


def bed_mass_kg(geometry, bed, material) -> float:
    """The bed's solids mass on this grid: its ``mass_kg``, else eps_s V rho_p."""
    if bed.mass_kg is not None:
        return float(bed.mass_kg)
    return bed.solids_fraction * bed_volume_m3(geometry, bed) * material.density_kg_m3


def seed_bed(geometry, bed, material, n_parcels=None, parcel_weight=None, rng=None, jitter=0.3):
    """Positions, velocities, diameters, densities and weights of one initial bed."""
    rng = rng or np.random.default_rng(0)
    g = geometry.grid
    volume = bed_volume_m3(geometry, bed)
    mass = bed_mass_kg(geometry, bed, material)
    if bed.mass_kg is not None and volume > 0 and mass / (volume * material.density_kg_m3) > 0.74:
        raise ValueError(f"initial_bed.mass: {mass:g} kg needs a solids fraction of "
                         f"{mass / (volume * material.density_kg_m3):.3f} in the {volume:.4g} m^3 of gas cells "
                         f"between {bed.z_bottom_m:g} and {bed.z_top_m:g} m at this cell size (at most 0.74): "
                         "refine the grid or lower the mass")
    d = np.asarray(material.diameters_m, float)
    f = np.asarray(material.mass_fractions, float)
    m_particle = material.density_kg_m3 * math.pi / 6.0 * d ** 3
    if n_parcels is None:
        if parcel_weight is None:
            raise ValueError("numerics: give n_parcels or parcel_weight")
        mean_particle_mass = 1.0 / np.sum(f / m_particle)        # mass-mean: M / (number of particles)
        n_parcels = max(1, int(round(mass / (parcel_weight * mean_particle_mass))))
    n_parcels = int(n_parcels)

    # lattice over the bed's bounding box of gas cells, spacing from the parcel volume
    frac_z = _bed_cells(geometry, bed.z_bottom_m, bed.z_top_m)
    columns = _columns(geometry, bed)
    mask = columns & (frac_z[None, None, :] > 0)
    idx = np.argwhere(mask)
    lo = np.array(g.origin) + idx.min(axis=0) * np.array(g.cell_size)
    hi = np.array(g.origin) + (idx.max(axis=0) + 1) * np.array(g.cell_size)
    lo[2] = max(lo[2], bed.z_bottom_m)
    hi[2] = min(hi[2], bed.z_top_m)
    extent = hi - lo
    spacing = (volume / n_parcels) ** (1.0 / 3.0)
    pts = None
    for _ in range(8):       # adjust the spacing until the lattice holds about n_parcels in the vessel
        counts = np.maximum(1, np.round(extent / spacing).astype(int))
        if bed.placement == "random":
            cand = lo + rng.random((int(np.prod(counts) * 1.0), 3)) * extent
        else:
            grids = [lo[a] + (np.arange(counts[a]) + 0.5) * extent[a] / counts[a] for a in range(3)]
            X, Y, Z = np.meshgrid(*grids, indexing="ij")
            cand = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
            cand += jitter * (rng.random(cand.shape) - 0.5) * (extent / counts)
        cells = np.floor((cand - np.array(g.origin)) / np.array(g.cell_size)).astype(int)
        cells = np.clip(cells, 0, np.array(g.shape) - 1)
        inside = columns[cells[:, 0], cells[:, 1], cells[:, 2]]
        inside &= (cand[:, 2] >= bed.z_bottom_m) & (cand[:, 2] <= bed.z_top_m)
        pts = cand[inside]
        ratio = len(pts) / n_parcels
        if abs(ratio - 1.0) < 0.02 or len(pts) == 0:
            break
        spacing *= ratio ** (1.0 / 3.0)
    if len(pts) == 0:
        raise ValueError(f"initial_bed: no parcel position falls inside the vessel between "
                         f"{bed.z_bottom_m} m and {bed.z_top_m} m")
    n = len(pts)
    # size classes by mass fraction (equal parcel mass), largest remainder
    share = f * n
    k = np.floor(share).astype(int)
    k[np.argsort(share - k)[::-1][: n - k.sum()]] += 1
    classes = np.repeat(np.arange(len(d)), k)
    rng.shuffle(classes)
    dp = d[classes]
    w = (mass / n) / m_particle[classes]
    return {"x": pts, "v": np.zeros((n, 3)), "d": dp, "rho": np.full(n, material.density_kg_m3), "w": w,
            "mass_kg": mass}


def seed_initial_beds(scene, geometry, rng):
    """All initial beds of a scene, concatenated; parcel counts split by bed mass.

    Per parcel also its bed's temperature, its material's heat capacity and, under
    ``composition``, its mass fractions (the bed's, else its material's: coke C and H on
    catalyst), for effects that register those parcel scalars."""
    beds = scene.initial_beds
    if not beds:
        return None
    masses = [bed_mass_kg(geometry, b, scene.material(b.material)) for b in beds]
    total = sum(masses)
    out = []
    for b, m in zip(beds, masses):
        n = None
        if scene.numerics.n_parcels is not None:
            n = max(1, int(round(scene.numerics.n_parcels * m / total)))
        out.append(seed_bed(geometry, b, scene.material(b.material), n, scene.numerics.parcel_weight, rng))
    comps = [dict(b.composition) if b.composition else dict(scene.material(b.material).composition) for b in beds]
    elements = sorted({el for c in comps for el in c})
    for b, o, c in zip(beds, out, comps):
        o["temperature_K"] = np.full(len(o["d"]), b.temperature_K)
        o["heat_capacity_J_kgK"] = np.full(len(o["d"]), scene.material(b.material).heat_capacity_J_kgK)
        o["composition"] = {el: np.full(len(o["d"]), float(c.get(el, 0.0))) for el in elements}
    keys = ("x", "v", "d", "rho", "w", "temperature_K", "heat_capacity_J_kgK")
    return {key: np.concatenate([o[key] for o in out]) for key in keys} | {
        "mass_kg": float(sum(o["mass_kg"] for o in out)),
        "composition": {el: np.concatenate([o["composition"][el] for o in out]) for el in elements}}
