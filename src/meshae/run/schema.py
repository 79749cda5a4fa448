"""Structured schemas of the Hydra configuration (``conf/``): every key and its type.

Hydra merges each YAML file into the dataclass registered for it, so a misspelt key or a value
of the wrong type fails at composition with the offending config path in the message (e.g.
``full_key: train.epochs``). Groups and their schemas:

* ``dataset/`` → :class:`DatasetConfig` (registry loader name + its params, hr, normalization).
* ``model/`` → :class:`PCAConfig`, :class:`FCAEConfig`, :class:`PatchPCAConfig` (a later model adds its own dataclass
  to ``MODEL_SCHEMAS`` and a ``<model>_schema`` default in its YAML file — or starts with
  ``generic_schema``, :class:`GenericModelConfig`, its kwargs under ``params``).
* ``train/`` → :class:`TrainConfig` (mirrors :class:`meshae.training.TrainSettings`).
* ``tracking/`` → :class:`TrackingConfig` (MLflow).
* ``experiment/`` → sets :class:`TableConfig` (one file per thesis table) and overrides others.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import II, MISSING

__all__ = ["Config", "register_schemas", "MODEL_SCHEMAS"]


@dataclass
class NormalizationConfig:
    """§8.2: meshes normalized into [-1, 1] keeping the aspect ratio before measuring RecErr."""

    mode: str = "sequence"  # sequence | shape | none
    method: str = "centered"  # centered | minmax


@dataclass
class DatasetConfig:
    name: str = MISSING  # the config's name: paths, table columns
    loader: str = MISSING  # name in meshae.datasets.registry
    params: Dict[str, Any] = field(default_factory=dict)
    latent_dim: int = 10  # hr the models use on this dataset (Table 8.1)
    normalization: NormalizationConfig = field(default_factory=NormalizationConfig)
    report_by: Optional[str] = None  # None: one column for the dataset; "sequence": one per sequence
    report_columns: Dict[str, str] = field(default_factory=dict)  # sequence name -> column name
    shape_key: Optional[List[str]] = None  # attributes that join components into one shape
    real_data: bool = False  # read from files (shared folder or data/raw), not generated
    # SR collection of the dataset (prepare_sr stage): "native" (already SR, SYN), "remesh"
    # (each sequence's template remeshed by the Table 7.1 remesh jobs, conf/remesh/*), None (none)
    semiregular: Optional[str] = None
    test_only: List[str] = field(default_factory=list)  # sequences never trained on (Table 8.6)


@dataclass
class ModelConfig:
    name: str = MISSING  # row of the tables, part of the paths
    arch: str = MISSING  # name in meshae.models.MODEL_REGISTRY
    latent_dim: int = II("dataset.latent_dim")
    eval_batch_size: int = 64
    seed_independent: bool = False  # result does not depend on the seed: tables run one seed
    closed_form: bool = False  # fitted in closed form: the optimizer settings (train.*) do not matter
    # train.* values this model overrides, whatever the experiment says (the thesis trains the
    # spatial CoSMA with lr 1e-3 and the spectral one with 1e-4 in the same tables)
    train: Dict[str, Any] = field(default_factory=dict)
    # per-connectivity models: connectivities with more vertices are not trained nor evaluated
    # (their table cells read "–"), e.g. MeshConv on the elephant, which the thesis could not train
    max_vertices: Optional[int] = None


@dataclass
class PCAConfig(ModelConfig):
    seed_independent: bool = True  # closed-form SVD fit
    closed_form: bool = True


@dataclass
class FCAEConfig(ModelConfig):
    hidden: List[int] = field(default_factory=lambda: [128])
    activation: str = "elu"
    dropout: float = 0.0


@dataclass
class GenericModelConfig(ModelConfig):
    """For a new model before it has a dataclass of its own: constructor kwargs under ``params``
    (untyped here; the model's constructor rejects unknown ones)."""

    params: Dict[str, Any] = field(default_factory=dict)


@dataclass
class PatchPCAConfig(ModelConfig):
    seed_independent: bool = True  # closed-form SVD fit
    closed_form: bool = True
    level: int = 4  # SR refinement level of the patches


@dataclass
class PatchFCAEConfig(ModelConfig):
    level: int = 4  # SR refinement level of the patches
    hidden: List[int] = field(default_factory=lambda: [64])
    activation: str = "elu"


@dataclass
class CoSMASpatialConfig(ModelConfig):
    """Spatial CoSMA (§5.2, Table 5.1; meshae.models.cosma.SpatialCoSMA). Thesis lr: train.lr=1e-3."""

    level: int = 4  # SR refinement level of the patches
    padding: int = 2  # padding size PS (Algorithm 2)
    channels: List[int] = field(default_factory=lambda: [16, 32])
    kernel_sizes: List[int] = field(default_factory=lambda: [2, 1, 1, 2, 1])  # KS of the five HexConvs
    surface_aware: bool = True  # eq. (5.9); False: plain patch MSE (Table 8.11)
    rotation_augment: bool = True  # random 0/120/240 degree patch rotations (§8.1)
    hex_backend: str = "axial"  # axial | hexagdly | gather (same outputs)
    patches_per_batch: Optional[int] = 100  # training batches of ~100 patches (the authors'); null: train.batch_size frames
    patch_scale: Any = 1.0  # factor on the centred patches: 1.0 the thesis's input; "auto" unit RMS (CoSMA.setup)


@dataclass
class CoSMASpectralConfig(ModelConfig):
    """Spectral CoSMA (§5.2, Table 5.1; meshae.models.cosma.SpectralCoSMA). Thesis lr: train.lr=1e-4."""

    level: int = 4
    padding: int = 2
    channels: List[int] = field(default_factory=lambda: [16, 32])
    K: int = 6  # Chebyshev polynomials per convolution
    surface_aware: bool = True
    rotation_augment: bool = True
    cheb_backend: str = "auto"  # auto (sparse on CPU, dense on GPU) | dense | sparse | stencil | pyg (same outputs)
    patches_per_batch: Optional[int] = 100  # training batches of ~100 patches (the authors'); null: train.batch_size frames
    patch_scale: Any = 1.0  # factor on the centred patches: 1.0 the thesis's input; "auto" unit RMS (CoSMA.setup)


@dataclass
class CoMAConfig(ModelConfig):
    """CoMA [RBSB18] (§4.2, §8.1, Table 8.1; meshae.models.baselines.coma.CoMA): Chebyshev
    convolutions on a QEM sampling hierarchy of the connectivity's template, one model per connectivity."""

    channels: List[int] = field(default_factory=lambda: [16, 16, 16, 32])  # encoder filters per level
    K: int = 6  # Chebyshev polynomials per convolution
    downsampling_factors: List[float] = field(default_factory=lambda: [4.0, 4.0, 4.0, 4.0])
    backend: str = "sparse"  # sparse (batched L̂ products) | pyg (torch_geometric ChebConv): same outputs
    loss: str = "mse"  # training loss: mse (eq. 2.3) | l1 (the papers' loss)


@dataclass
class Neural3DMMConfig(ModelConfig):
    """Neural3DMM [BBP+19] (§4.2, §8.1, Table 8.1; meshae.models.baselines.neural3dmm.Neural3DMM):
    spiral convolutions on the same sampling hierarchy, one model per connectivity."""

    encoder_channels: List[int] = field(default_factory=lambda: [16, 32, 64, 128])
    decoder_channels: List[int] = field(default_factory=lambda: [128, 64, 32, 32, 16])  # FC output, then per level
    downsampling_factors: List[float] = field(default_factory=lambda: [4.0, 4.0, 4.0, 4.0])
    spiral_rings: List[int] = field(default_factory=lambda: [2, 2, 1, 1])  # the authors' step_sizes
    dilation: List[int] = field(default_factory=lambda: [2, 2, 1, 1])
    spiral_lengths: Optional[List[int]] = None  # None: int(mean + 2 std) of each level's spiral lengths (authors)
    reference_vertex: int = 0  # template vertex the spirals are oriented by
    loss: str = "mse"  # training loss: mse (eq. 2.3) | l1 (the papers' loss)


@dataclass
class SubdivNetConfig(ModelConfig):
    """SubdivNet autoencoder (§8.5, Tables 8.1, 8.11; meshae.models.baselines.subdivnet.SubdivNetAutoencoder):
    SubdivNet face convolutions on the SR mesh of each connectivity, one model per connectivity."""

    encoder_channels: List[int] = field(default_factory=lambda: [16, 6])  # one pooling after each
    decoder_channels: List[int] = field(default_factory=lambda: [32, 16])  # one unpooling before each
    loss: str = "mse"  # training loss: mse (eq. 2.3) | l1 (the papers' loss)


@dataclass
class MeshConvConfig(ModelConfig):
    """MeshConv [ZWL+20] (§4.2, §8.1, Table 8.1; meshae.models.baselines.meshconv.MeshConv): spatially
    varying convolutions on a strided vertex sampling; latent_dim is the code per latent vertex (hr = latent_dim · n_L)."""

    encoder_channels: List[int] = field(default_factory=lambda: [32, 64, 128])  # first conv, then per sampling step
    decoder_channels: List[int] = field(default_factory=lambda: [128, 64, 32])
    levels: int = 2  # sampling steps (horse 8,431 -> 2,274 -> 442; the thesis's code 9 · 454)
    stride: int = 2
    radius_pool: int = 2
    radius_unpool: int = 2
    basis_size: int = 17  # M, kernels of each layer's weight basis
    residual_rate: float = 0.9
    latent_vertices: List[int] = field(default_factory=lambda: [0])
    loss: str = "mse"  # training loss: mse (eq. 2.3) | l1 (the papers' loss)


@dataclass
class CCLBAEConfig(ModelConfig):
    """CCLB-AE (§5.3, Table 5.2; meshae.models.cclb_ae.CCLBAutoencoder); latent_dim must be k2 · features."""

    features: int = 40  # F, DiffusionNet features per vertex
    k2: int = 26  # CCLB dimension (k1 = k2 = 1: global pooling, Lemma 1)
    k1: Optional[int] = None  # functional-map size; None: k2 + 5 (Fig. 2.6)
    k_eig: int = 128  # eigenpairs of the DiffusionNet operators
    width: int = 128  # DiffusionNet C_width
    n_blocks: int = 4  # DiffusionNet blocks per side
    mlp_hidden: List[int] = field(default_factory=lambda: [128, 128])
    dropout: float = 0.0
    operators: str = "frame"  # frame (every frame's own operators, the authors') | template (the connectivity's)
    maps: str = "supervised"  # supervised (identity within a sequence) | unsupervised (Table 8.8)
    lambda_rec: float = 0.0  # weight of the distance-matrix loss (§5.3.4: 10 with unsupervised maps)
    loss_vertices: int = 20000  # the distance-matrix loss resamples larger meshes to this many vertices
    map_params: Dict[str, Any] = field(default_factory=dict)  # maps between templates (meshae.correspondence.maps.unsupervised_p2p_map kwargs)
    frame_map_params: Dict[str, Any] = field(default_factory=dict)  # maps of frames to their template (maps: unsupervised)
    oracle_maps: List[str] = field(default_factory=list)  # control: parts (pooling, targets) using the true frame maps (maps: unsupervised)


MODEL_SCHEMAS = {"pca_schema": PCAConfig, "fc_ae_schema": FCAEConfig, "patch_pca_schema": PatchPCAConfig,
                 "patch_fc_ae_schema": PatchFCAEConfig,
                 "cosma_spatial_schema": CoSMASpatialConfig, "cosma_spectral_schema": CoSMASpectralConfig,
                 "coma_schema": CoMAConfig, "neural3dmm_schema": Neural3DMMConfig,
                 "subdivnet_schema": SubdivNetConfig, "meshconv_schema": MeshConvConfig, "cclb_ae_schema": CCLBAEConfig,
                 "generic_schema": GenericModelConfig}


@dataclass
class TrainConfig:
    epochs: int = 10
    batch_size: int = 16
    lr: float = 1e-3
    lr_decay: float = 1.0  # step decay: lr * lr_decay ** ((epoch - 1) // lr_decay_every)
    lr_decay_every: int = 0  # 0: constant learning rate
    weight_decay: float = 0.0
    betas: List[float] = field(default_factory=lambda: [0.9, 0.999])  # Adam's (beta1, beta2)
    seed: int = 0
    device: str = "auto"  # auto | cpu | cuda
    checkpoint_every: int = 5
    test_every: int = 0  # test RecErr in the history and MLflow every this many epochs (0: never)
    threads: int = 1
    progress: bool = True


@dataclass
class TrackingConfig:
    enabled: bool = True
    uri: Optional[str] = None  # None: sqlite:///<paths.results>/mlflow.db
    experiment: str = II("table.name")  # one MLflow experiment per thesis table
    log_checkpoint: bool = True


@dataclass
class TableConfig:
    name: str = "adhoc"  # = the experiment file's name
    thesis_table: Optional[str] = None  # e.g. "8.5"
    title: str = ""
    datasets: List[str] = field(default_factory=list)
    models: List[str] = field(default_factory=list)
    seeds: List[int] = field(default_factory=lambda: [0, 1, 2])
    columns: List[str] = field(default_factory=list)  # empty: the datasets' names
    thesis_columns: Dict[str, Optional[str]] = field(default_factory=dict)
    scale: float = 1.0  # errors are printed times this (the thesis prints SYN x100)
    include_thesis_models: bool = True
    notes: List[str] = field(default_factory=list)
    # train here, test there (Table 8.7): {training dataset: [datasets its runs are also evaluated on]};
    # their columns are named <column>_from_<training dataset>
    test_on: Dict[str, List[str]] = field(default_factory=dict)
    # {dataset: its one-connectivity datasets}: a per-connectivity model (the baselines, PCA, FC-AE)
    # trains one job per listed dataset instead of one for all its connectivities, e.g. gallop ->
    # [gallop_horse, gallop_camel, gallop_elephant] (§8.1's one model per animal): the animals train
    # in parallel and tables of one animal share the runs
    per_connectivity_datasets: Dict[str, List[str]] = field(default_factory=dict)
    # {model: [split datasets it does not run on]}: e.g. MeshConv's model.max_vertices rules out the
    # elephant (its cell reads "–", the reason in the table's notes)
    not_run: Dict[str, List[str]] = field(default_factory=dict)
    # meshae-table only: build <name>_partial from the runs evaluated so far (the missing ones listed
    # in its notes) instead of failing; the full table's files are never written this way
    partial: bool = False


@dataclass
class TimeseriesSearchConfig:
    """The grid searched on the training simulations only (§9.2.2: the thesis reports the
    values it chose beside its results)."""

    rank: List[int] = field(default_factory=lambda: [5, 10, 20, 40, 80, 120])  # r_DMD (clipped to the data's rank)
    tau: List[int] = field(default_factory=lambda: [1, 2, 3])
    d: List[int] = field(default_factory=lambda: [2, 3, 4, 5])
    hidden: List[int] = field(default_factory=lambda: [50, 100, 130])  # r_NN
    validation_fraction: float = 0.3  # of the training simulations, held out to score a setting


@dataclass
class TimeseriesNNConfig:
    epochs: int = 500  # full-batch Adam steps (the thesis gives no training settings for its NN)
    lr: float = 3e-3
    weight_decay: float = 0.0
    seeds: List[int] = field(default_factory=lambda: [0, 1, 2])  # "mean and std of three training runs"


@dataclass
class TimeseriesConfig:
    """Time-series prediction in a joint embedding (§9.2, Table 9.5): see meshae.studies.timeseries."""

    n_steps: int = 29  # e: the first e time steps of every simulation
    inputs: List[int] = field(default_factory=lambda: [10, 12])  # s: given steps
    k: int = 3  # kNN
    methods: List[str] = field(default_factory=lambda: ["knn", "dmd", "dmd_delay", "nn_delay"])
    separate: List[str] = field(default_factory=lambda: ["dmd_delay"])  # one predictor per component too
    search: TimeseriesSearchConfig = field(default_factory=TimeseriesSearchConfig)
    nn: TimeseriesNNConfig = field(default_factory=TimeseriesNNConfig)
    thesis_dataset: str = "truck"  # whose Table 9.5 values stand beside ours


@dataclass
class EvaluateConfig:
    dataset: Optional[str] = None  # evaluate the run on this dataset (conf/dataset/<name>) instead of its own


@dataclass
class PathsConfig:
    results: str = "results"
    prepared: str = "${paths.results}/prepare/${dataset.name}"
    prepared_sr: str = "${paths.results}/prepare_sr/${dataset.name}"
    remeshed: str = "${paths.results}/remesh"  # <remeshed>/<loader>/<sequence>.npz (Table 7.1's remesh jobs)
    # None: content-addressed, <results>/train/<dataset>/<model>/seed<k>-<train config hash>
    # (meshae.run.config.run_dir_of), so that two tables with the same run share it
    run_dir: Optional[str] = None
    eval_dir: str = "${paths.results}/evaluate/${table.name}/${dataset.name}/${model.name}/seed${train.seed}"
    tables: str = "${paths.results}/tables"


@dataclass
class Config:
    dataset: DatasetConfig = MISSING
    model: ModelConfig = MISSING
    train: TrainConfig = field(default_factory=TrainConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    table: TableConfig = field(default_factory=TableConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)
    paths: PathsConfig = field(default_factory=PathsConfig)
    timeseries: TimeseriesConfig = field(default_factory=TimeseriesConfig)
    # Free-form groups of other stages (conf/remesh/ of the remeshing study): typed by their owners.
    remesh: Optional[Dict[str, Any]] = None


def register_schemas() -> None:
    """Put the schemas into Hydra's ConfigStore (idempotent; a no-op once they are there, since
    storing the 16 structured schemas costs ~80 ms, a third of one composition)."""
    store = ConfigStore.instance()
    models = store.repo.get("model", {})
    if "meshae_schema.yaml" in store.repo and all(f"{name}.yaml" in models for name in MODEL_SCHEMAS):
        return
    store.store(name="meshae_schema", node=Config)
    store.store(group="dataset", name="dataset_schema", node=DatasetConfig)
    store.store(group="train", name="train_schema", node=TrainConfig)
    store.store(group="tracking", name="tracking_schema", node=TrackingConfig)
    for name, node in MODEL_SCHEMAS.items():
        store.store(group="model", name=name, node=node)
