"""Snakemake job of stage 'evaluate': runs meshae.run.steps.evaluate_step (see meshae.run.snakemake_job)."""

from meshae.run.snakemake_job import run_job

run_job(snakemake, "evaluate")  # noqa: F821  (snakemake is injected by Snakemake)
