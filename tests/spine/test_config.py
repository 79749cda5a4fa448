"""Hydra configuration: every experiment composes, wrong keys/types fail naming the path,
stage hashes react only to what their stage depends on."""

from __future__ import annotations

import pytest
import yaml

from meshae.paths import project_root

from meshae.run.config import ConfigError, compose_config, config_hash, experiment_names, flatten, run_plan

EXTERNAL = set(yaml.safe_load((project_root() / "workflow/config.yaml").read_text())["external_tables"])
THESIS_TABLES = {"table_8_2": "8.2", "table_8_3": "8.3", "table_8_4": "8.4", "table_8_5": "8.5"}


def test_every_experiment_file_composes_with_each_of_its_runs():
    names = experiment_names()
    assert {"syn", "beams", "gallop", "smoke", *THESIS_TABLES} <= set(names)
    for name in names:
        if name in EXTERNAL:  # built by another rule file (the remeshing study), not a reconstruction table
            continue
        plan = run_plan(name)  # composes experiment x dataset x model; checks table.name == file name
        cfg = compose_config([f"experiment={name}"])
        assert cfg.table.name == name and cfg.tracking.experiment == name
        split = {d for listed in cfg.table.datasets for d in cfg.table.per_connectivity_datasets.get(listed, [])}
        unsplit = {d for d in cfg.table.datasets if d not in cfg.table.per_connectivity_datasets}
        assert unsplit | split <= {spec.dataset for spec in plan} <= set(cfg.table.datasets) | split
        assert {spec.model for spec in plan} == set(cfg.table.models)
        for spec in plan:
            assert spec.run_dir.endswith(f"train/{spec.dataset}/{spec.model}/seed{spec.seed}-{spec.config_hash}")
        if name in THESIS_TABLES:
            assert cfg.table.thesis_table == THESIS_TABLES[name]


def test_an_experiment_may_not_change_shared_prepared_data(tmp_path, monkeypatch):
    import shutil

    from meshae.run.config import CONF_DIR_ENV, config_dir

    conf = tmp_path / "conf"
    shutil.copytree(config_dir(), conf)
    (conf / "experiment/bad.yaml").write_text(
        "# @package _global_\ntable:\n  name: bad\n  datasets: [syn]\n  models: [pca]\n"
        "dataset:\n  params:\n    n_grid: 5\n")
    monkeypatch.setenv(CONF_DIR_ENV, str(conf))
    with pytest.raises(ConfigError, match=r"changes dataset.loader/params of 'syn'.*conf/dataset/<variant>.yaml"):
        run_plan("bad")


def test_run_plan_counts_and_seed_independent_pca():
    plan = run_plan("syn")
    assert sorted((s.model, s.seed) for s in plan) == [("fc_ae", 0), ("fc_ae", 1), ("fc_ae", 2), ("patch_pca", 0), ("pca", 0)]
    assert len({s.config_hash for s in plan}) == 5
    # the main job's SYN table and Table 8.5 share their runs (same train config: one run, two tables)
    assert {s.run_dir for s in plan} <= {s.run_dir for s in run_plan("table_8_5")}
    assert {s.prepared_sr is not None for s in plan if s.model == "patch_pca"} == {True}
    gallop = compose_config(["experiment=table_8_2", "model=pca"])
    assert gallop.model.latent_dim == gallop.dataset.latent_dim == 16  # hr from the dataset
    assert list(gallop.dataset.params.animals) == ["horse", "camel", "elephant"]
    no_elephant = compose_config(["dataset=gallop_no_elephant"])
    assert list(no_elephant.dataset.params.animals) == ["horse", "camel"] and no_elephant.dataset.loader == "gallop"


@pytest.mark.parametrize(
    "overrides, path",
    [
        (["train.epochs=abc"], "train.epochs"),
        (["model=fc_ae", "model.hidden=[a]"], r"model.hidden\[0\]"),
        (["model.hiden=3"], "model.hiden"),
        (["+train.foo=1"], "train.foo"),
        (["dataset.latent_dim=1.5"], "dataset.latent_dim"),
        (["train.device=gpu"], "train.device"),
        (["dataset.normalization.mode=global"], "dataset.normalization.mode"),
    ],
)
def test_wrong_key_or_type_fails_with_the_config_path(overrides, path):
    with pytest.raises(ConfigError, match=path):
        compose_config(overrides)


def test_unknown_group_option_lists_the_available_ones():
    with pytest.raises(ConfigError, match=r"Could not find 'dataset/nope'(.|\n)*gallop"):
        compose_config(["dataset=nope"])


def test_stage_hashes_change_only_with_what_the_stage_depends_on():
    base = compose_config(["experiment=syn", "model=fc_ae"])
    hashes = {stage: config_hash(base, stage) for stage in ("prepare", "train", "evaluate", "table")}

    def changed(overrides):
        cfg = compose_config(["experiment=syn", "model=fc_ae", *overrides])
        return {stage for stage, value in hashes.items() if config_hash(cfg, stage) != value}

    assert changed([]) == set()
    assert changed(["model.hidden=[64]"]) == {"train", "evaluate"}
    assert changed(["dataset.params.noise_std=0.2"]) == {"prepare", "train", "evaluate"}
    assert changed(["dataset.shape_key=[alpha]"]) == {"evaluate"}
    assert changed(["train.progress=false", "train.threads=2", "paths.results=/elsewhere"]) == set()
    assert changed(["train.test_every=1", "train.checkpoint_every=1"]) == set()  # read the model, never change it
    assert changed(["table.title=other"]) == {"table"}
    # settings that change nothing keep the hashes of the runs made before their keys existed
    assert changed(["train.lr_decay_every=55"]) == set()  # lr_decay 1.0: a constant rate
    assert changed(["model.max_vertices=null"]) == set()
    assert changed(["train.lr_decay=0.7", "train.lr_decay_every=55"]) == {"train", "evaluate"}
    assert changed(["train.betas=[0.9,0.999]"]) == set()  # torch's default Adam
    assert changed(["train.betas=[0.9,0.99]"]) == {"train", "evaluate"}
    assert changed(["model.max_vertices=100"]) == {"train", "evaluate"}


def test_the_baselines_default_loss_leaves_their_hashes_as_before_the_key_existed():
    from omegaconf import OmegaConf

    cfg = compose_config(["experiment=syn", "model=coma_syn", "model.loss=mse"])  # coma_syn trains with L1
    legacy = OmegaConf.to_container(cfg)  # the config as it was before model.loss existed
    del legacy["model"]["loss"]
    assert config_hash(OmegaConf.create(legacy), "train") == config_hash(cfg, "train")
    l1 = compose_config(["experiment=syn", "model=coma_syn"])
    assert l1.model.loss == "l1" and config_hash(l1, "train") != config_hash(cfg, "train")


def test_flatten_for_mlflow_params():
    flat = flatten({"train": {"lr": 0.001, "seed": 1}, "model": {"hidden": [8, 4]}, "empty": {}})
    assert flat == {"train.lr": 0.001, "train.seed": 1, "model.hidden": "[8, 4]", "empty": "{}"}


def test_model_kwargs_from_typed_and_generic_model_configs(tmp_path, monkeypatch):
    import shutil

    from meshae.models import build_model
    from meshae.run.config import CONF_DIR_ENV, config_dir
    from meshae.run.steps import model_kwargs

    typed = compose_config(["model=fc_ae", "model.hidden=[32, 16]"])
    assert model_kwargs(typed) == {"hidden": [32, 16], "activation": "elu", "dropout": 0.0}
    assert model_kwargs(compose_config(["model=pca"])) == {}
    conf = tmp_path / "conf"
    shutil.copytree(config_dir(), conf)
    (conf / "model/new_ae.yaml").write_text(
        "defaults:\n  - generic_schema\n  - _self_\nname: new_ae\narch: fc_ae\nparams:\n  hidden: [8]\n")
    monkeypatch.setenv(CONF_DIR_ENV, str(conf))
    generic = compose_config(["model=new_ae", "+model.params.activation=tanh"])
    assert model_kwargs(generic) == {"hidden": [8], "activation": "tanh"}
    model = build_model(generic.model.arch, 153, generic.model.latent_dim, **model_kwargs(generic))
    assert model.encoder[0].out_features == 8 and type(model.encoder[1]).__name__ == "Tanh"


def test_one_run_has_one_hash_whichever_experiment_composes_it():
    """A CoSMA run's effective settings are ``train`` with ``model.train`` on top, and it batches
    by patches: Tables 8.2 and 8.7 compose the same GALLOP run and must find it under one key."""
    hashes = {experiment: config_hash(compose_config([f"experiment={experiment}", "dataset=gallop",
                                                       "model=cosma_spectral"]), "train")
              for experiment in ("table_8_2", "table_8_7")}
    assert len(set(hashes.values())) == 1, hashes
    base = compose_config(["experiment=table_8_2", "dataset=gallop", "model=cosma_spectral"])
    assert config_hash(compose_config(["experiment=table_8_2", "dataset=gallop", "model=cosma_spectral",
                                       "train.batch_size=3"]), "train") == config_hash(base, "train")
    assert config_hash(compose_config(["experiment=table_8_2", "dataset=gallop", "model=cosma_spectral",
                                       "train.lr=0.5"]), "train") == config_hash(base, "train")  # model.train wins
    assert config_hash(compose_config(["experiment=table_8_2", "dataset=gallop", "model=cosma_spectral",
                                       "model.train.lr=0.5"]), "train") != config_hash(base, "train")


def test_table_8_10_plans_table_8_2s_own_runs():
    """Table 8.10 reads the run.json of Table 8.2's CoSMA and CCLB-AE runs: the same run folders."""
    of_8_2 = {(s.model, s.seed): s.run_dir for s in run_plan("table_8_2")}
    of_8_10 = run_plan("table_8_10")
    assert {s.model for s in of_8_10} == {"cosma_spatial", "cosma_spectral", "cclb_ae"} and len(of_8_10) == 9
    assert all(s.run_dir == of_8_2[(s.model, s.seed)] for s in of_8_10)



def test_table_8_2_trains_its_one_model_per_animal_models_one_job_per_animal():
    """table.per_connectivity_datasets: PCA, FC-AE and the baselines of Table 8.2 train on the
    per-animal datasets (the runs of the horse tables and the per-animal baseline table), the joint
    models on all of GALLOP; MeshConv not on the elephant (table.not_run)."""
    from collections import Counter

    from meshae.run.config import table_members

    plan = run_plan("table_8_2")
    jobs = Counter((s.dataset, s.model) for s in plan)
    animals = ("gallop_horse", "gallop_camel", "gallop_elephant")
    for model in ("fc_ae", "coma", "neural3dmm", "subdivnet"):
        assert [jobs[(d, model)] for d in (*animals, "gallop")] == [3, 3, 3, 0]
    assert [jobs[(d, "pca")] for d in animals] == [1, 1, 1]
    assert [jobs[(d, "meshconv")] for d in (*animals, "gallop")] == [3, 3, 0, 0]
    for model in ("patch_pca", "cosma_spatial", "cosma_spectral", "cclb_ae"):
        assert [jobs[(d, model)] for d in animals] == [0, 0, 0] and jobs[("gallop", model)] >= 1
    per_animal = {(s.dataset, s.model, s.seed): s.run_dir for s in run_plan("table_8_2_baselines_per_animal")}
    assert per_animal and all(run_dir == next(s.run_dir for s in plan if (s.dataset, s.model, s.seed) == key)
                              for key, run_dir in per_animal.items())
    horse = {(s.model, s.seed): s.run_dir for s in run_plan("table_8_2_baselines_horse_reduced")}
    assert horse[("coma", 0)] == next(s.run_dir for s in plan if (s.dataset, s.model, s.seed) == ("gallop_horse", "coma", 0))
    datasets, _ = table_members("table_8_2_baselines_reduced")  # not split: one job for all animals
    assert "gallop_horse" not in datasets


@pytest.mark.parametrize("table_yaml, error", [
    ("  per_connectivity_datasets:\n    gallop: [gallop_horse, gallop_camel]\n", "not the sequences of gallop"),
    ("  per_connectivity_datasets:\n    gallop: [gallop_horse, gallop_camel, gallop_elephant]\n"
     "  not_run:\n    coma: [gallop_cat]\n", r"table.not_run\[coma\] .* names \['gallop_cat'\]"),
    ("  per_connectivity_datasets:\n    gallop: [gallop_horse, syn]\n", "a split needs datasets of gallop's loader"),
])
def test_a_per_connectivity_split_must_hold_the_datasets_sequences(tmp_path, monkeypatch, table_yaml, error):
    import shutil

    from meshae.run.config import CONF_DIR_ENV, config_dir

    conf = tmp_path / "conf"
    shutil.copytree(config_dir(), conf)
    (conf / "experiment/split.yaml").write_text(
        "# @package _global_\ndefaults:\n  - override /dataset: gallop\ntable:\n  name: split\n"
        "  datasets: [gallop]\n  models: [coma]\n" + table_yaml)
    monkeypatch.setenv(CONF_DIR_ENV, str(conf))
    with pytest.raises(ConfigError, match=error):
        run_plan("split")

def test_run_config_is_the_plans_run_and_refuses_a_model_outside_it():
    from meshae.run.config import run_config

    cfg = run_config("table_8_6_cosma_reduced", "cosma_spectral", 0, "/tmp/meshae-results")
    assert cfg.model.train.epochs == 30 and list(cfg.dataset.test_only) == ["elephant"]
    assert cfg.paths.results == "/tmp/meshae-results"
    with pytest.raises(ConfigError, match="no run of model 'fc_ae'"):
        run_config("table_8_6_cosma_reduced", "fc_ae")
    camel = run_config("table_8_2_baselines_per_animal", "coma", 0, dataset="gallop_camel")
    assert camel.dataset.name == "gallop_camel" and list(camel.dataset.params.animals) == ["camel"]
    assert run_config("table_8_2_baselines_per_animal", "coma").dataset.name == "gallop_horse"
    with pytest.raises(ConfigError, match="on gallop_elephant"):
        run_config("table_8_2_baselines_horse_reduced", "coma", 0, dataset="gallop_elephant")


def test_compose_config_memo_returns_an_independent_copy_each_call():
    first = compose_config(["experiment=syn", "model=pca"])
    first.train.seed = 99
    assert compose_config(["experiment=syn", "model=pca"]).train.seed == 0


def test_run_plan_is_cached_on_disk_and_moves_with_the_results_folder(monkeypatch):
    """The cached plan equals a fresh composition, also for another results folder (which must
    enter nothing but the path fields), and a second call composes nothing."""
    import meshae.run.config as config

    first = run_plan("table_8_6_cosma_reduced", ["paths.results=/tmp/plan-a"])
    fresh_b = config._compose_run_plan("table_8_6_cosma_reduced", ["paths.results=/tmp/plan-b"])

    def no_composition(*args, **kwargs):
        raise AssertionError("composed although the plan is cached")

    monkeypatch.setattr(config, "_compose_run_plan", no_composition)
    assert run_plan("table_8_6_cosma_reduced", ["paths.results=/tmp/plan-a"]) == first
    cached_b = run_plan("table_8_6_cosma_reduced", ["paths.results=/tmp/plan-b"])
    assert cached_b == fresh_b and cached_b != first
    assert all(spec.run_dir.startswith("/tmp/plan-b/train/") for spec in cached_b)
    members = config.table_members("table_8_6_cosma_reduced", ["paths.results=/tmp/plan-b"])
    assert members == (frozenset({"gallop"}), frozenset({"patch_pca", "cosma_spectral", "cosma_spatial"}))


def test_run_plan_cache_follows_the_conf_files_and_never_hides_an_error(tmp_path, monkeypatch):
    import shutil

    from meshae.run.config import CONF_DIR_ENV, config_dir

    conf = tmp_path / "conf"
    shutil.copytree(config_dir(), conf)
    monkeypatch.setenv(CONF_DIR_ENV, str(conf))
    experiment = conf / "experiment/cached.yaml"
    experiment.write_text("# @package _global_\ntable:\n  name: cached\n  datasets: [syn]\n  models: [fc_ae]\n  seeds: [0]\n")
    assert [s.seed for s in run_plan("cached")] == [0]
    experiment.write_text(experiment.read_text().replace("seeds: [0]", "seeds: [0, 1]"))
    assert [s.seed for s in run_plan("cached")] == [0, 1]  # an edited experiment file is re-planned
    experiment.write_text(experiment.read_text().replace("name: cached", "name: other"))
    for _ in range(2):  # a plan that does not compose is not cached: every call fails the same way
        with pytest.raises(ConfigError, match="sets table.name='other'; it must be 'cached'"):
            run_plan("cached")


def test_an_unreadable_cached_plan_is_composed_anew():
    import meshae.run.config as config

    plan = run_plan("smoke", ["paths.results=/tmp/plan-c"])
    cache = config._plan_cache_file("smoke", ["paths.results=/tmp/plan-c"])
    for damaged in ("{\"runs\": [", "{\"runs\": [{\"table\": \"smoke\"}]}"):
        cache.write_text(damaged)
        assert run_plan("smoke", ["paths.results=/tmp/plan-c"]) == plan


def test_cclb_ae_configs_train_with_the_authors_optimizer_and_dropout():
    """The CCLB-AE's settings from the authors' DISCO-AE configs and §8.1: Adam (0.9, 0.99) for every
    CCLB-AE, dropout with unsupervised maps only; the TrainSettings a run gets carry them."""
    from meshae.run.config import to_plain
    from meshae.run.steps import train_settings

    def composed(model, *overrides):
        return compose_config(["experiment=table_8_9", f"model={model}", *overrides])

    for model in ("cclb_ae", "cclb_k2_26", "cclb_ae_syn", "global_pooling_supervised", "cclb_ae_unsupervised"):
        assert train_settings(to_plain(composed(model))).betas == (0.9, 0.99), model
    assert composed("cclb_ae").model.dropout == 0.0
    assert composed("cclb_ae_unsupervised").model.dropout == composed("cclb_ae_no_rec_loss").model.dropout == 0.5
    assert train_settings(to_plain(composed("cclb_ae_torch_adam"))).betas == (0.9, 0.999)
    # a reduced experiment's own model.train (epochs, schedule) merges with the model's betas
    reduced = compose_config(["experiment=cclb_schedule_reduced", "model=cclb_ae"])
    settings = train_settings(to_plain(reduced))
    assert (settings.epochs, settings.lr_decay_every, settings.betas) == (24, 9, (0.9, 0.99))
    assert config_hash(reduced, "train") != config_hash(
        compose_config(["experiment=cclb_schedule_reduced", "model=cclb_ae_torch_adam"]), "train")


def test_the_cclb_ae_without_oracle_maps_keeps_its_hash_from_before_the_key_existed():
    from omegaconf import OmegaConf

    cfg = compose_config(["experiment=table_8_8_reduced", "model=cclb_ae_unsupervised"])
    legacy = OmegaConf.to_container(cfg)
    assert legacy["model"].pop("oracle_maps") == []
    assert config_hash(OmegaConf.create(legacy), "train") == config_hash(cfg, "train")
    control = compose_config(["experiment=table_8_8_reduced", "model=cclb_ae_unsupervised_true_targets"])
    assert list(control.model.oracle_maps) == ["targets"]
    assert config_hash(control, "train") != config_hash(cfg, "train")


def test_the_fine_maps_cclb_ae_differs_from_the_unsupervised_one_only_in_its_frame_maps():
    from meshae.run.steps import model_kwargs

    default = compose_config(["experiment=table_8_8_fine_maps_reduced", "model=cclb_ae_unsupervised"])
    fine = compose_config(["experiment=table_8_8_fine_maps_reduced", "model=cclb_ae_unsupervised_fine_maps"])
    kwargs, fine_kwargs = model_kwargs(default), model_kwargs(fine)
    assert fine_kwargs.pop("frame_map_params") == {"k_final": 300, "zoomout_samples": 4000}
    assert kwargs.pop("frame_map_params") == {}
    assert fine_kwargs == kwargs
    assert config_hash(fine, "train") != config_hash(default, "train")
    deformed = compose_config(["experiment=table_8_8_fine_maps_reduced", "model=cclb_ae_unsupervised_deformed_maps"])
    deformed_kwargs = model_kwargs(deformed)
    assert deformed_kwargs.pop("frame_map_params") == {"k_final": 300, "zoomout_samples": 4000,
                                                       "deform_k": 50, "deform_weight": 1.0}
    assert deformed_kwargs == kwargs
    cheap = compose_config(["experiment=table_8_8_deformed_maps_reduced", "model=cclb_ae_unsupervised_deformed_k100_maps"])
    cheap_kwargs = model_kwargs(cheap)
    assert cheap_kwargs.pop("frame_map_params") == {"deform_k": 50, "deform_weight": 1.0}
    assert cheap_kwargs == kwargs
    assert config_hash(cheap, "train") not in {config_hash(fine, "train"), config_hash(default, "train")}


def test_the_fine_maps_table_shares_the_unsupervised_schedule_tables_runs():
    for model in ("cclb_ae_unsupervised", "cclb_ae_unsupervised_true_maps"):
        here = compose_config(["experiment=table_8_8_fine_maps_reduced", f"model={model}"])
        there = compose_config(["experiment=table_8_8_unsupervised_schedule_reduced", f"model={model}"])
        assert config_hash(here, "train") == config_hash(there, "train")
    for model in ("cclb_ae_unsupervised", "cclb_ae_unsupervised_deformed_maps"):
        here = compose_config(["experiment=table_8_8_deformed_maps_reduced", f"model={model}"])
        there = compose_config(["experiment=table_8_8_fine_maps_reduced", f"model={model}"])
        assert config_hash(here, "train") == config_hash(there, "train")
    reverse_table = ["experiment=table_8_8_reverse_maps_reduced"]
    assert config_hash(compose_config([*reverse_table, "model=cclb_ae_unsupervised"]), "train") == config_hash(
        compose_config(["experiment=table_8_8_deformed_maps_reduced", "model=cclb_ae_unsupervised"]), "train")
    reverse = compose_config([*reverse_table, "model=cclb_ae_unsupervised_reverse_maps"])
    assert dict(reverse.model.frame_map_params) == {"reverse_zoomout": True}
    assert list(compose_config(reverse_table).table.models) == ["cclb_ae_unsupervised_reverse_maps", "cclb_ae_unsupervised"]


def test_the_camel_table_trains_as_the_horse_rows_on_the_camel_alone():
    from omegaconf import OmegaConf

    for model in ("cclb_ae_unsupervised_xyz_reverse_maps", "cclb_ae_unsupervised_xyz_maps", "cclb_ae_unsupervised",
                  "cclb_ae_unsupervised_deformed_k100_maps", "cclb_ae_unsupervised_true_maps"):
        camel = compose_config(["experiment=table_8_8_camel_reduced", f"model={model}", "dataset=gallop_camel"])
        horse = compose_config(["experiment=table_8_8_deformed_maps_reduced", f"model={model}"])
        assert OmegaConf.to_container(camel.model) == OmegaConf.to_container(horse.model)
        assert camel.model.train.epochs == 48 and camel.model.train.lr_decay_every == 18
        assert list(camel.dataset.params.animals) == ["camel"]
        assert config_hash(camel, "train") != config_hash(horse, "train")
    table = compose_config(["experiment=table_8_8_camel_reduced"]).table
    assert list(table.datasets) == ["gallop_camel"] and list(table.seeds) == [0]
    assert list(table.models) == ["cclb_ae_unsupervised_xyz_reverse_maps", "cclb_ae_unsupervised_xyz_maps",
                                  "cclb_ae_unsupervised", "cclb_ae_unsupervised_true_maps"]
    reverse = compose_config(["experiment=table_8_8_camel_reduced", "model=cclb_ae_unsupervised_xyz_reverse_maps"])
    assert dict(reverse.model.frame_map_params) == {"xyz_descriptors": 5, "reverse_zoomout": True}


def test_the_elephant_table_trains_as_the_camel_table_on_the_elephant_alone():
    from omegaconf import OmegaConf

    for model in ("cclb_ae_unsupervised_xyz_reverse_maps", "cclb_ae_unsupervised"):
        elephant = compose_config(["experiment=table_8_8_elephant_reduced", f"model={model}", "dataset=gallop_elephant"])
        camel = compose_config(["experiment=table_8_8_camel_reduced", f"model={model}", "dataset=gallop_camel"])
        assert OmegaConf.to_container(elephant.model) == OmegaConf.to_container(camel.model)
        assert list(elephant.dataset.params.animals) == ["elephant"]
        assert config_hash(elephant, "train") != config_hash(camel, "train")
    table = compose_config(["experiment=table_8_8_elephant_reduced"]).table
    assert list(table.datasets) == ["gallop_elephant"] and list(table.columns) == ["elephant"]
    assert list(table.models) == ["cclb_ae_unsupervised_xyz_reverse_maps", "cclb_ae_unsupervised"]


def test_the_true_map_seed_table_reuses_the_schedule_tables_seed_0():
    seeds_table = ["experiment=table_8_8_true_map_seeds_reduced", "model=cclb_ae_unsupervised_true_maps"]
    schedule = ["experiment=table_8_8_unsupervised_schedule_reduced", "model=cclb_ae_unsupervised_true_maps"]
    assert config_hash(compose_config(seeds_table), "train") == config_hash(compose_config(schedule), "train")
    table = compose_config(["experiment=table_8_8_true_map_seeds_reduced"]).table
    assert list(table.models) == ["cclb_ae_unsupervised_true_maps"] and list(table.seeds) == [0, 1]
    assert compose_config(seeds_table).model.maps == "supervised"


def _baseline_train(overrides):
    from meshae.run.config import _effective_train, to_plain

    cfg = compose_config(overrides)
    return cfg, _effective_train(to_plain(cfg, ("dataset", "model", "train")))


def test_the_baselines_train_the_papers_300_epochs_at_batch_4_and_the_horse_tables_reuse_table_8_2s_runs():
    for model, loss, lr_decay in (("coma", "l1", 1.0), ("neural3dmm", "l1", 0.99), ("subdivnet", "mse", 1.0)):
        horse, train = _baseline_train(["experiment=table_8_2_baselines_horse_reduced", f"model={model}"])
        assert (train["epochs"], train["lr"], train["batch_size"], horse.model.loss) == (300, 1.0e-3, 4, loss)
        assert train.get("lr_decay", 1.0) == lr_decay
        assert list(horse.dataset.params.animals) == ["horse"]
        thesis_table = compose_config(["experiment=table_8_2", "dataset=gallop_horse", f"model={model}"])
        assert config_hash(horse, "train") == config_hash(thesis_table, "train")
        per_animal = compose_config(["experiment=table_8_2_baselines_per_animal", f"model={model}"])
        assert config_hash(per_animal, "train") == config_hash(horse, "train")
    _, meshconv = _baseline_train(["experiment=table_8_2", "model=meshconv"])
    assert meshconv["batch_size"] == 16  # not measured at batch 4


def test_the_baseline_controls_differ_from_the_defaults_in_the_one_setting_their_name_says():
    from meshae.run.config import to_plain

    def differs(control, model):
        base_cfg, base = _baseline_train(["experiment=table_8_2_baselines_horse_reduced", f"model={model}"])
        control_cfg, changed = _baseline_train(["experiment=table_8_2_baselines_horse_reduced", f"model={control}"])
        assert {**to_plain(control_cfg, ["model"])["model"], "name": model, "train": None} == \
            {**to_plain(base_cfg, ["model"])["model"], "train": None}
        assert set(changed) == set(base)
        return {key: value for key, value in changed.items() if base[key] != value}

    assert differs("coma_batch16", "coma") == {"batch_size": 16}
    assert differs("subdivnet_batch16", "subdivnet") == {"batch_size": 16}
    assert differs("coma_lr_decay", "coma") == {"lr_decay": 0.99, "lr_decay_every": 1}
    assert differs("neural3dmm_batch16", "neural3dmm") == {"batch_size": 16}
    assert differs("neural3dmm_constant_lr", "neural3dmm") == {"lr_decay": 1.0}
    assert differs("neural3dmm_batch16_constant_lr", "neural3dmm") == {"batch_size": 16, "lr_decay": 1.0}
    for model in ("coma_batch16", "coma", "neural3dmm_batch16_constant_lr", "neural3dmm"):  # the 3-seed table's seed 0
        seeds = compose_config(["experiment=table_8_2_baselines_horse_seeds_reduced", f"model={model}"])
        horse = compose_config(["experiment=table_8_2_baselines_horse_reduced", f"model={model}"])
        assert list(seeds.table.seeds) == [0, 1, 2]
        assert config_hash(seeds, "train") == config_hash(horse, "train")


def test_the_50_epoch_baseline_table_keeps_the_setting_it_was_measured_with():
    cfg, train = _baseline_train(["experiment=table_8_2_baselines_reduced", "model=subdivnet_batch16"])
    assert (train["epochs"], train["batch_size"], cfg.model.loss) == (50, 16, "mse")
    assert list(cfg.table.models) == ["subdivnet_batch16", "meshconv"]
