"""Snakemake job of stage 'prepare': runs meshae.run.steps.prepare_step (see meshae.run.snakemake_job)."""

from meshae.run.snakemake_job import run_job

run_job(snakemake, "prepare")  # noqa: F821  (snakemake is injected by Snakemake)
