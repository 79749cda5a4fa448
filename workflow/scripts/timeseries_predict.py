"""Snakemake job of the time-series study, stage 'predict' (see meshae.run.timeseries_jobs)."""

from meshae.run.timeseries_jobs import run_timeseries_job

run_timeseries_job(snakemake, "predict")  # noqa: F821  (snakemake is injected by Snakemake)
