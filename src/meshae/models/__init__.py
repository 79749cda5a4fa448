"""Mesh autoencoders: the common interface (:mod:`.base`) and the models built on it.

Importing this package registers the built-in models with :func:`meshae.models.base.build_model`.
"""

from meshae.models.base import MODEL_REGISTRY, MeshAutoencoder, build_model, register_model
from meshae.models.baselines.pca import PCAAutoencoder
from meshae.models.fc_ae import FullyConnectedAutoencoder

__all__ = [
    "MeshAutoencoder",
    "MODEL_REGISTRY",
    "build_model",
    "register_model",
    "PCAAutoencoder",
    "FullyConnectedAutoencoder",
]
