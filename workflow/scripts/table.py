"""Snakemake job of stage 'table': runs meshae.run.steps.table_step (see meshae.run.snakemake_job)."""

from meshae.run.snakemake_job import run_job

run_job(snakemake, "table")  # noqa: F821  (snakemake is injected by Snakemake)
