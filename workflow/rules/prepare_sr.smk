# Stage 1b: the SR collection of a dataset (semi-regular frames, hierarchy, parametrization both
# ways) for the models that take semi-regular meshes. Its remeshings are the Table 7.1 remesh
# jobs' results (rules/remesh.smk): one remeshing per shape, shared by Table 7.1 and every SR model.


rule prepare_sr:
    input:
        unpack(sr_inputs),
    output:
        f"{RESULTS}/prepare_sr/{{dataset}}/index.json",
    params:
        config_hash=lambda wildcards: prepare_hash(wildcards.dataset),
    log:
        f"{RESULTS}/logs/prepare_sr/{{dataset}}.log",
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    conda:
        "../../environment.yml"
    script:
        "../scripts/prepare_sr.py"
