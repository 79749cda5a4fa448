# Stage 4: one thesis-style table from the evaluations of its runs.


rule table:
    input:
        lambda wildcards: [f"{spec.eval_dir}/summary.json" for spec in run_plan(wildcards.table)],
    output:
        md=f"{RESULTS}/tables/{{table}}.md",
        csv=f"{RESULTS}/tables/{{table}}.csv",
    wildcard_constraints:
        table=RECONSTRUCTION_TABLE,
    params:
        config_hash=lambda wildcards: table_hash(wildcards.table),
    log:
        f"{RESULTS}/logs/tables/{{table}}.log",
    threads: config["threads"]["table"]
    conda:
        "../../environment.yml"
    script:
        "../scripts/table.py"
