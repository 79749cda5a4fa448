"""Snakemake job of the remeshing study, stage 'table' (see meshae.run.remesh_jobs)."""

from meshae.run.remesh_jobs import run_remesh_job

run_remesh_job(snakemake, "table")  # noqa: F821  (snakemake is injected by Snakemake)
