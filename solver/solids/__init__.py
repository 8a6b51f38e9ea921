"""Solids models on parcels: MP-PIC (``mppic``), its packing solve and close-pack projection.

``MODELS``: the solids models this version runs (``Model`` refuses the others of
``solver.scene.SOLIDS_MODELS``); suites parametrized over it take in a model as it lands.
"""
MODELS = ("mppic",)
