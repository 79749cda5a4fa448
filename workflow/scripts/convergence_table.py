"""Snakemake job of Table 8.10: runs meshae.run.steps.convergence_table_step (see meshae.run.snakemake_job)."""

from meshae.run.snakemake_job import run_job

run_job(snakemake, "convergence_table")  # noqa: F821  (snakemake is injected by Snakemake)
