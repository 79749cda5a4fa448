"""Snakemake job of the time-series study, stage 'features' (see meshae.run.timeseries_jobs)."""

from meshae.run.timeseries_jobs import run_timeseries_job

run_timeseries_job(snakemake, "features")  # noqa: F821  (snakemake is injected by Snakemake)
