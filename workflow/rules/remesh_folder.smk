# The remesher as a tool over a user's folder (meshae.run.remesh_folder, also `meshae-remesh`):
#
#   snakemake -c2 remesh_folder --config remesh_folder=PATH [remesh_folder_config=NAME]
#
# writes results/remesh_folder/<name>/ per input (SR mesh as OBJ/PLY/npz, report.{json,md}) and
# results/remesh_folder/summary.{json,md}; a changed PATH or NAME re-runs the job (params).


rule remesh_folder:
    input:
        remesh_folder_input,
    output:
        summary=report(f"{RESULTS}/remesh_folder/summary.md", category="Remeshing your meshes"),
        json=f"{RESULTS}/remesh_folder/summary.json",
    params:
        folder=lambda wildcards: str(remesh_folder_input(wildcards)),
        config_name=config.get("remesh_folder_config", "default"),
    log:
        f"{RESULTS}/logs/remesh_folder.log",
    threads: 1
    resources:
        mem_mb=8000,
        runtime=240,
    conda:
        "../../environment.yml"
    script:
        "../scripts/remesh_folder.py"
