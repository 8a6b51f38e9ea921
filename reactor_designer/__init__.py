"""reactor-designer: design numbers for gas-solid fluidized-bed reactors.

Entry points: ``load_plant(name_or_path, overrides={})`` and ``run(plant, out_dir, end_time_s=None)``.
"""
__version__ = "0.1.0"
