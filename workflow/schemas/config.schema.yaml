$schema: "https://json-schema.org/draft/2020-12/schema"
description: Snakemake configuration of the meshae workflow (workflow/config.yaml)
type: object
additionalProperties: false
properties:
  results:
    type: string
    minLength: 1
    description: output root; rules write <results>/<stage>/...
  main_tables:
    type: array
    items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
    description: experiment names (conf/experiment/<name>.yaml) built by the default target
  thesis_tables:
    type: array
    items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
    description: experiment names built by the `thesis` target
  overrides:
    type: array
    items: {type: string}
    description: Hydra overrides applied to every run
  threads:
    type: object
    additionalProperties: false
    properties:
      prepare: {type: integer, minimum: 1}
      train: {type: integer, minimum: 1}
      evaluate: {type: integer, minimum: 1}
      table: {type: integer, minimum: 1}
    required: [prepare, train, evaluate, table]
  external_tables:
    type: object
    additionalProperties: {type: string, pattern: "^[A-Za-z0-9_.-]+[.]smk$"}
    description: tables built by other rule files, name -> rule file in workflow/rules/
  remesh_folder:
    type: string
    description: a mesh file or folder for the remesh_folder target (meshae-remesh as a rule)
  remesh_folder_config:
    type: string
    description: conf/remesh/<name>.yaml for the remesh_folder target (default "default")
required: [external_tables, results, main_tables, thesis_tables, overrides, threads]
