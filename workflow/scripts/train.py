"""Snakemake job of stage 'train': runs meshae.run.steps.train_step (see meshae.run.snakemake_job)."""

from meshae.run.snakemake_job import run_job

run_job(snakemake, "train")  # noqa: F821  (snakemake is injected by Snakemake)
