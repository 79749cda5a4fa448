"""Snakemake job of stage 'prepare_sr': runs meshae.run.steps.prepare_sr_step (see meshae.run.snakemake_job)."""

from meshae.run.snakemake_job import run_job

run_job(snakemake, "prepare_sr")  # noqa: F821  (snakemake is injected by Snakemake)
