# Local run: `snakemake --workflow-profile workflow/profiles/local` (or -c N on the command line).
cores: 2
keep-going: true
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
latency-wait: 5
default-resources:
  mem_mb: 4000
  runtime: 60
