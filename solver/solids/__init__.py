"""Solids models on parcels: MP-PIC (``mppic``), its packing solve and close-pack projection."""
