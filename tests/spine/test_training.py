"""The shared loop: determinism, checkpoint + resume, NaN guard, devices."""

from __future__ import annotations

import pytest
import torch

from meshae.models import build_model
from meshae.training import TrainingDivergedError, TrainSettings, load_checkpoint, resolve_device, train_model

from .helpers import low_rank_sequence

FRAMES = low_rank_sequence("grid", n_frames=40, n_test=0).vertices


def _settings(**changes) -> TrainSettings:
    values = dict(epochs=6, batch_size=8, lr=1e-3, seed=3, device="cpu", checkpoint_every=2, progress=False)
    values.update(changes)
    return TrainSettings(**values)


def _model():
    return build_model("fc_ae", FRAMES.shape[1], 3, hidden=[32], dropout=0.2)  # dropout: RNG state matters


def _weights(model):
    return {key: value.detach().clone() for key, value in model.state_dict().items() if torch.is_tensor(value)}


class _StopAfter:
    """Callback that interrupts training after a given epoch (like a killed job)."""

    def __init__(self, epoch: int):
        self.epoch = epoch

    def __call__(self, epoch, metrics):
        if epoch == self.epoch:
            raise KeyboardInterrupt


def test_same_seed_same_weights_other_seed_other_weights():
    a, b, c = _model(), _model(), _model()
    train_model(a, FRAMES, _settings())
    train_model(b, FRAMES, _settings())
    train_model(c, FRAMES, _settings(seed=4))
    for key, value in _weights(a).items():
        torch.testing.assert_close(value, _weights(b)[key], rtol=0, atol=0)
    assert any(not torch.equal(value, _weights(c)[key]) for key, value in _weights(a).items())


def test_resume_after_interruption_equals_uninterrupted_run(tmp_path):
    reference = _model()
    full = train_model(reference, FRAMES, _settings())
    checkpoint = tmp_path / "resume.pt"
    interrupted = _model()
    with pytest.raises(KeyboardInterrupt):
        # stops after epoch 5; the last checkpoint is from epoch 4
        train_model(interrupted, FRAMES, _settings(), checkpoint_path=checkpoint, fingerprint="cfg",
                    callbacks=[_StopAfter(5)])
    assert load_checkpoint(checkpoint)["epoch"] == 4
    resumed_model = _model()
    resumed = train_model(resumed_model, FRAMES, _settings(), checkpoint_path=checkpoint, fingerprint="cfg")
    assert resumed.resumed_from_epoch == 4 and len(resumed.history) == 6
    for key, value in _weights(reference).items():
        torch.testing.assert_close(_weights(resumed_model)[key], value, rtol=0, atol=0)
    assert [h["train_loss"] for h in resumed.history] == [h["train_loss"] for h in full.history]
    # a finished checkpoint is not trained again; one of another config is ignored
    again = _model()
    assert train_model(again, FRAMES, _settings(), checkpoint_path=checkpoint, fingerprint="cfg").resumed_from_epoch == 6
    fresh = train_model(_model(), FRAMES, _settings(), checkpoint_path=checkpoint, fingerprint="other")
    assert fresh.resumed_from_epoch == 0


def test_nan_loss_stops_with_epoch_and_batch_in_message():
    model = _model()
    original = model.loss
    calls = {"n": 0}

    def loss_turning_nan(vertices, reconstruction, key=None):
        calls["n"] += 1
        value = original(vertices, reconstruction)
        return value * float("nan") if calls["n"] == 8 else value  # 5 batches per epoch: epoch 2, batch 3

    model.loss = loss_turning_nan
    with pytest.raises(TrainingDivergedError, match=r"loss became nan at epoch 2, batch 3"):
        train_model(model, FRAMES, _settings())


def test_closed_form_model_goes_through_the_same_entry_point(tmp_path):
    pca = build_model("pca", FRAMES.shape[1], 3)
    result = train_model(pca, FRAMES, _settings(), checkpoint_path=tmp_path / "pca.pt")
    assert len(result.history) == 1 and result.final_loss < 1e-12  # rank-3 data (float32), hr = 3
    assert load_checkpoint(tmp_path / "pca.pt")["closed_form"] is True


def test_device_choice():
    assert resolve_device("cpu").type == "cpu"
    assert resolve_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="torch sees no CUDA device"):
            resolve_device("cuda")
    with pytest.raises(ValueError, match="must be 'auto', 'cpu' or 'cuda"):
        resolve_device("tpu")


def test_settings_validate_values():
    with pytest.raises(ValueError, match="train.epochs must be at least 1"):
        TrainSettings(epochs=0)
    with pytest.raises(ValueError, match="train.lr must be positive"):
        TrainSettings(lr=0.0)


def test_step_learning_rate_decay_follows_the_epoch(monkeypatch):
    """train.lr_decay every train.lr_decay_every epochs (the CCLB-AE authors' 0.7 every 55)."""
    settings = TrainSettings(epochs=5, lr=1e-2, lr_decay=0.5, lr_decay_every=2)
    assert [settings.lr_at(epoch) for epoch in range(1, 6)] == pytest.approx([1e-2, 1e-2, 5e-3, 5e-3, 2.5e-3])
    assert TrainSettings(lr=1e-3).lr_at(100) == 1e-3
    with pytest.raises(ValueError, match="lr_decay"):
        TrainSettings(lr_decay=1.5, lr_decay_every=3)
    used = []
    step = torch.optim.Adam.step

    def recording_step(self, *args, **kwargs):
        used.append(self.param_groups[0]["lr"])
        return step(self, *args, **kwargs)

    monkeypatch.setattr(torch.optim.Adam, "step", recording_step)
    model = build_model("fc_ae", 20, 2)
    torch.manual_seed(0)
    train_model(model, torch.randn(8, 20, 3), TrainSettings(epochs=5, batch_size=8, lr=1e-2, lr_decay=0.5,
                                                             lr_decay_every=2, progress=False, threads=1))
    assert used == pytest.approx([1e-2, 1e-2, 5e-3, 5e-3, 2.5e-3])  # one batch per epoch


def test_adam_betas_reach_the_optimizer_and_change_the_training(tmp_path):
    """train.betas (the CCLB-AE authors' Adam: beta2 = 0.99): the optimizer runs with them, and a
    different beta2 gives different weights from the same seed."""
    with pytest.raises(ValueError, match="train.betas must be two numbers"):
        TrainSettings(betas=(0.9, 1.0))
    default, authors = _model(), _model()
    train_model(default, FRAMES, _settings(), checkpoint_path=tmp_path / "default.pt")
    train_model(authors, FRAMES, _settings(betas=[0.9, 0.99]), checkpoint_path=tmp_path / "authors.pt")
    assert load_checkpoint(tmp_path / "default.pt")["optimizer"]["param_groups"][0]["betas"] == (0.9, 0.999)
    assert load_checkpoint(tmp_path / "authors.pt")["optimizer"]["param_groups"][0]["betas"] == (0.9, 0.99)
    assert any(not torch.allclose(value, _weights(authors)[key]) for key, value in _weights(default).items())
