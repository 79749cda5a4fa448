"""Snakemake job of the remesher over a user's folder (see meshae.run.remesh_folder)."""

from meshae.run.remesh_folder import run_folder_job

run_folder_job(snakemake)  # noqa: F821  (snakemake is injected by Snakemake)
