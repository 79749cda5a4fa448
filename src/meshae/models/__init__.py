"""Mesh autoencoders: the common interface (:mod:`.base`) and the models built on it.

Importing this package registers the built-in models with :func:`meshae.models.base.build_model`.
"""

from meshae.models.base import MODEL_REGISTRY, ConnectivityInfo, MeshAutoencoder, build_model, model_class, register_model
from meshae.models.baselines.coma import CoMA
from meshae.models.baselines.meshconv import MeshConv
from meshae.models.baselines.neural3dmm import Neural3DMM
from meshae.models.baselines.pca import PCAAutoencoder
from meshae.models.baselines.subdivnet import SubdivNetAutoencoder
from meshae.models.cclb_ae import CCLBAutoencoder
from meshae.models.cosma import SpatialCoSMA, SpectralCoSMA
from meshae.models.fc_ae import FullyConnectedAutoencoder
from meshae.models.patch_ae import PatchAutoencoder
from meshae.models.patch_pca import PatchPCA

__all__ = [
    "MeshAutoencoder",
    "ConnectivityInfo",
    "model_class",
    "PatchPCA",
    "PatchAutoencoder",
    "MODEL_REGISTRY",
    "build_model",
    "register_model",
    "PCAAutoencoder",
    "CoMA",
    "MeshConv",
    "Neural3DMM",
    "SubdivNetAutoencoder",
    "FullyConnectedAutoencoder",
    "SpatialCoSMA",
    "SpectralCoSMA",
    "CCLBAutoencoder",
]
