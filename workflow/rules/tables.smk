# Stage 4: one thesis-style table from the evaluations of its runs.


rule table:
    input:
        lambda wildcards: [f"{spec.eval_dir}/summary.json" for spec in run_plan(wildcards.table)],
    output:
        md=report(f"{RESULTS}/tables/{{table}}.md", category="Tables", labels={"table": "{table}", "format": "markdown"}),
        csv=report(f"{RESULTS}/tables/{{table}}.csv", category="Tables", labels={"table": "{table}", "format": "csv"}),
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
