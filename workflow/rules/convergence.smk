# Table 8.10 (§8.2.5): training time and convergence speed of a table's runs, from their run.json.
#
#   convergence_table   results/tables/<table>.{md,csv}   (config["external_tables"] entries naming
#                       convergence.smk: table_8_10, the runs of conf/experiment/table_8_10.yaml)
#
# Its helpers (convergence_inputs, CONVERGENCE_TABLE) are in common.smk.


rule convergence_table:
    input:
        unpack(convergence_inputs),
    output:
        md=report(f"{RESULTS}/tables/{{table}}.md", category="Tables", labels={"table": "{table}", "format": "markdown"}),
        csv=report(f"{RESULTS}/tables/{{table}}.csv", category="Tables", labels={"table": "{table}", "format": "csv"}),
    wildcard_constraints:
        table=CONVERGENCE_TABLE,
    params:
        config_hash=lambda wildcards: table_hash(wildcards.table),
    log:
        f"{RESULTS}/logs/tables/{{table}}.log",
    threads: 1
    conda:
        "../../environment.yml"
    script:
        "../scripts/convergence_table.py"
