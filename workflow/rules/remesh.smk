# Semi-regular remeshing (chapter 6, §7.2) and Table 7.1 (§7.2.3).
#
#   remesh          results/remesh/<dataset>/<shape>.npz          pipeline result of the template
#                   (meshae.run.remesh_jobs.remesh_shape_job; also cached by content under data/cache)
#   remesh_errors   results/remesh/errors/<dataset>/<shape>.json  per-frame errors, ours + authors' SR
#   table_7_1_md    results/tables/table_7_1.{md,csv}             (target: `snakemake -c2 table_7_1`)
#
# Settings: conf/experiment/table_7_1.yaml (shapes, which conf/remesh/<config> each uses) and
# conf/remesh/*.yaml (pipeline); config["overrides"] apply. The plan and the job bodies are in
# meshae.run.remesh_jobs.


rule remesh:
    output:
        f"{RESULTS}/remesh/{{dataset}}/{{shape}}.npz",
    wildcard_constraints:
        shape="[A-Za-z0-9_]+",
    params:
        config_hash=remesh_hash,
    log:
        f"{RESULTS}/logs/remesh/{{dataset}}/{{shape}}.log",
    threads: 1
    resources:
        mem_mb=8000,
        runtime=60,
    conda:
        "../../environment.yml"
    script:
        "../scripts/remesh.py"


rule remesh_errors:
    input:
        f"{RESULTS}/remesh/{{dataset}}/{{shape}}.npz",
    output:
        f"{RESULTS}/remesh/errors/{{dataset}}/{{shape}}.json",
    wildcard_constraints:
        shape="[A-Za-z0-9_]+",
    params:
        frame_stride=remesh_frame_stride,
    log:
        f"{RESULTS}/logs/remesh/errors/{{dataset}}/{{shape}}.log",
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    conda:
        "../../environment.yml"
    script:
        "../scripts/remesh_errors.py"


rule table_7_1_md:
    input:
        lambda wildcards: [f"{RESULTS}/remesh/errors/{dataset}/{shape}.json" for dataset, shape, _ in remesh_shapes()],
    output:
        md=report(f"{RESULTS}/tables/table_7_1.md", category="Tables", labels={"table": "table_7_1", "format": "markdown"}),
        csv=report(f"{RESULTS}/tables/table_7_1.csv", category="Tables", labels={"table": "table_7_1", "format": "csv"}),
    params:
        notes=remesh_table_notes,
    log:
        f"{RESULTS}/logs/tables/table_7_1.log",
    threads: 1
    conda:
        "../../environment.yml"
    script:
        "../scripts/table_7_1.py"
