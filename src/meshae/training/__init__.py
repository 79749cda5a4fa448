"""Training: the loop shared by all models (seeding, checkpoints, resume, NaN guard, devices)."""

from meshae.training.loop import (
    TrainingDivergedError,
    TrainResult,
    TrainSettings,
    load_checkpoint,
    resolve_device,
    seed_everything,
    train_model,
)

__all__ = [
    "TrainSettings",
    "TrainResult",
    "TrainingDivergedError",
    "load_checkpoint",
    "resolve_device",
    "seed_everything",
    "train_model",
]
