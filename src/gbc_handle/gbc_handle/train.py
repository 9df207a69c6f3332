"""Training the pair classifier by backpropagation, and the paper's 10-fold validation.

Training data are ordered pairs of part codes, `pairs` (N, 2, 8), with `first_is_handle`
(N,) saying whether part 0 of the pair is the one a person grasps. Every pair is used in
both orders. Training is full-batch Adam on the logistic loss in float64 on one thread,
seeded, so the same data and config give bit-identical weights.

`TrainConfig.members` > 1 trains that many copies of the paper's net from consecutive seeds
(side by side, each on its own loss) and averages their scores. Which hidden-layer optimum
a single 5-unit net lands in depends strongly on its seed, and so does its answer on
objects unlike the training set; the average is far steadier. The mean of K nets with h
units each is exactly one net with K h units (hidden layers side by side, output weights
divided by K), so the ensemble is stored and run as one HandleModel.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from gbc_common.coding import BEND, CODE_LENGTH, EXPONENT_COLUMNS, SIZE_COLUMNS, TAPER_COLUMNS
from gbc_common.errors import ErrorCode, GbcError
from gbc_handle.model import HandleModel, pair_inputs
from gbc_handle.network import PairMLPStack

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class TrainConfig:
    hidden_units: int = 5
    epochs: int = 2000
    learning_rate: float = 0.02
    weight_decay: float = 1e-4
    seed: int = 0
    members: int = 1  # nets averaged (seeds seed, seed + 1, ...); 1 = the paper's single net
    augment_copies: int = 0  # jittered copies of every training pair (0: the paper's data only)
    augment_noise: float = 0.0  # jitter scale, see jitter_pairs

    def as_dict(self) -> dict[str, float | int]:
        return dataclasses.asdict(self)


# What the shipped weights are: the mean of 5 of the paper's 5-unit nets (seeds 0-4),
# trained for 500 epochs on the pairs plus 8 jittered copies of each. The jitter was chosen
# by leave-one-archetype-out accuracy on the training set (0.68 without; 0.77, 0.76, 0.76
# at noise 0.15, 0.2, 0.25). The epochs were chosen on a development set of 69 multi-part
# catalogue objects at seeds disjoint from the test seeds (bench_handle's DEV_SEEDS):
# averaged over 5 ensembles of each recipe, 500 epochs recover 61.8 handles, 1000 61.0,
# 2000 59.2 (2000 without jitter: 60.0); stopping early keeps the nets from fitting fine
# detail of the training codes.
SHIPPED_CONFIG = TrainConfig(members=5, epochs=500, augment_copies=8, augment_noise=0.15)

# Jitter of each code entry, in units of augment_noise.
SIZE_JITTER, EXPONENT_JITTER, TAPER_JITTER, BEND_JITTER = 1.0, 1.0, 0.5, 1.5
MIN_EXPONENT = 0.05
# Jittered tapers stay in the fitter's range: |k| <= 1 keeps 1 + k z / a3 >= 0 on the part.
MAX_TAPER = 1.0


def jitter_pairs(
    pairs: np.ndarray, first_is_handle: np.ndarray, copies: int, noise: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """The pairs followed by `copies` jittered copies (same labels), seeded.

    Fitted codes of one shape vary from mesh to mesh (exponents, a small taper or bend
    the fit picks up); training on jittered codes keeps the net from hanging its answer on
    such details. Sizes are scaled by exp(N(0, noise)), exponents and tapers shifted, the
    bending angle shifted and kept >= 0 (its canonical sign).
    """
    rng = np.random.default_rng(seed)
    jittered = np.repeat(pairs[None], copies, axis=0)

    def shifts(columns: slice | int, jitter: float) -> np.ndarray:
        return rng.normal(0.0, jitter * noise, jittered[..., columns].shape)

    jittered[..., SIZE_COLUMNS] *= np.exp(shifts(SIZE_COLUMNS, SIZE_JITTER))
    jittered[..., EXPONENT_COLUMNS] = np.maximum(
        jittered[..., EXPONENT_COLUMNS] + shifts(EXPONENT_COLUMNS, EXPONENT_JITTER), MIN_EXPONENT
    )
    jittered[..., TAPER_COLUMNS] = np.clip(
        jittered[..., TAPER_COLUMNS] + shifts(TAPER_COLUMNS, TAPER_JITTER), -MAX_TAPER, MAX_TAPER
    )
    jittered[..., BEND] = np.abs(jittered[..., BEND] + shifts(BEND, BEND_JITTER))
    return (
        np.concatenate([pairs, jittered.reshape(-1, *pairs.shape[1:])]),
        np.concatenate([first_is_handle, np.tile(first_is_handle, copies)]),
    )


def _check(pairs: np.ndarray, first_is_handle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.asarray(pairs, dtype=np.float64)
    labels = np.asarray(first_is_handle, dtype=np.float64).reshape(-1)
    if pairs.ndim != 3 or pairs.shape[1:] != (2, CODE_LENGTH) or pairs.shape[0] != labels.size:
        raise GbcError(ErrorCode.INVALID_INPUT, f"pairs must be (N, 2, {CODE_LENGTH}) with N labels, got "
                       f"{pairs.shape} and {labels.size} labels")
    if pairs.shape[0] == 0:
        raise GbcError(ErrorCode.INVALID_INPUT, "no training pairs")
    if not set(np.unique(labels)) <= {0.0, 1.0}:
        raise GbcError(ErrorCode.INVALID_INPUT, "labels must be 0 or 1")
    return pairs, labels


def _both_orders(
    pairs: np.ndarray, labels: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a, b = pair_inputs(pairs[:, 0], pairs[:, 1])
    return np.concatenate([a, b]), np.concatenate([b, a]), np.concatenate([labels, 1.0 - labels])


def _train_members(
    codes_a: np.ndarray,
    codes_b: np.ndarray,
    targets: np.ndarray,
    mean: np.ndarray,
    scale: np.ndarray,
    config: TrainConfig,
    progress: Progress | None,
) -> tuple[list[HandleModel], list[float]]:
    seeds = [config.seed + member for member in range(config.members)]
    net = PairMLPStack(config.hidden_units, mean, scale, seeds)
    optimiser = torch.optim.Adam(
        net.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    ta, tb = torch.from_numpy(codes_a), torch.from_numpy(codes_b)
    ty = torch.from_numpy(targets).expand(config.members, -1)
    for epoch in range(config.epochs):
        optimiser.zero_grad()
        member_losses = torch.nn.functional.binary_cross_entropy_with_logits(
            net(ta, tb), ty, reduction="none"
        ).mean(dim=1)
        member_losses.sum().backward()  # each member gets its own loss's gradient
        optimiser.step()
        if progress is not None and (epoch + 1) % 50 == 0:
            progress(epoch + 1, config.epochs)
    return net.to_models(), member_losses.detach().numpy().tolist()


def average_models(models: list[HandleModel], metadata: dict | None = None) -> HandleModel:
    """The exact mean of nets that share one input standardisation, as one wider net."""
    if not models:
        raise GbcError(ErrorCode.INVALID_INPUT, "no models to average")
    first = models[0]
    for model in models[1:]:
        same = np.array_equal(model.feature_mean, first.feature_mean) and np.array_equal(
            model.feature_scale, first.feature_scale
        )
        if not same:
            raise GbcError(ErrorCode.INVALID_INPUT, "averaged models must share their standardisation")
    count = len(models)
    return HandleModel(
        hidden_weight=np.concatenate([m.hidden_weight for m in models]),
        hidden_bias=np.concatenate([m.hidden_bias for m in models]),
        output_weight=np.concatenate([m.output_weight for m in models]) / count,
        output_bias=float(np.mean([m.output_bias for m in models])),
        feature_mean=first.feature_mean.copy(),
        feature_scale=first.feature_scale.copy(),
        metadata=dict(metadata or {}),
    )


def train_members(
    pairs: np.ndarray,
    first_is_handle: np.ndarray,
    config: TrainConfig = TrainConfig(),
    progress: Progress | None = None,
) -> tuple[list[HandleModel], list[float]]:
    """The `config.members` nets (seeds config.seed, config.seed + 1, ...), each as if trained
    alone, and their final losses."""
    pairs, labels = _check(pairs, first_is_handle)
    if config.members < 1 or config.hidden_units < 1 or config.epochs < 1:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"members, hidden_units and epochs must be "
                       f">= 1, got {config}")
    if config.augment_copies < 0 or not 0.0 <= config.augment_noise <= 1.0:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"augment_copies must be >= 0 and "
                       f"augment_noise in [0, 1], got {config}")
    if config.augment_copies > 0 and config.augment_noise > 0.0:
        pairs, labels = jitter_pairs(
            pairs, labels, config.augment_copies, config.augment_noise, config.seed
        )
    codes_a, codes_b, targets = _both_orders(pairs, labels)
    every_code = np.concatenate([codes_a, codes_b])
    mean = every_code.mean(axis=0)
    scale = every_code.std(axis=0)
    scale[scale < 1e-9] = 1.0  # a constant feature (e.g. no bending anywhere) stays constant
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _train_members(codes_a, codes_b, targets, mean, scale, config, progress)
    finally:
        torch.set_num_threads(threads)


def train(
    pairs: np.ndarray,
    first_is_handle: np.ndarray,
    config: TrainConfig = TrainConfig(),
    progress: Progress | None = None,
    metadata: dict | None = None,
) -> HandleModel:
    """Fit the antisymmetric 16-h-1 network (or the mean of `config.members` of them, seeds
    config.seed, config.seed + 1, ...); returns the numpy inference model."""
    members, losses = train_members(pairs, first_is_handle, config, progress)
    info = {"train_config": config.as_dict(), "final_loss": float(np.mean(losses))}
    if config.members > 1:
        info["member_final_losses"] = losses
    return average_models(members, {**info, **(metadata or {})})


def accuracy(model: HandleModel, pairs: np.ndarray, first_is_handle: np.ndarray) -> float:
    """Fraction of pairs (in both orders) whose handle the model picks."""
    pairs, labels = _check(pairs, first_is_handle)
    codes_a, codes_b, targets = _both_orders(pairs, labels)
    predicted = model.pair_score(codes_a, codes_b) > 0.0
    return float(np.mean(predicted == (targets > 0.5)))


@dataclass
class CrossValidation:
    train_accuracy: list[float]
    test_accuracy: list[float]
    fold_of_example: np.ndarray
    wrong_test_examples: list[int]

    @property
    def mean_train(self) -> float:
        return float(np.mean(self.train_accuracy))

    @property
    def mean_test(self) -> float:
        return float(np.mean(self.test_accuracy))


def cross_validate(
    pairs: np.ndarray,
    first_is_handle: np.ndarray,
    config: TrainConfig = TrainConfig(),
    folds: int = 10,
    seed: int = 0,
    groups: np.ndarray | None = None,
    progress: Progress | None = None,
) -> CrossValidation:
    """k-fold cross-validation: examples split at random into `folds` parts (seeded).

    With `groups` (one integer per example), each group is one fold instead (e.g. leave one
    archetype out), and `folds` is ignored.
    """
    pairs, labels = _check(pairs, first_is_handle)
    count = labels.size
    if groups is not None:
        _, fold_of_example = np.unique(np.asarray(groups), return_inverse=True)
    else:
        if not 2 <= folds <= count:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"folds must be in [2, {count}]")
        order = np.random.default_rng(seed).permutation(count)
        fold_of_example = np.empty(count, dtype=np.int64)
        fold_of_example[order] = np.arange(count) % folds
    fold_count = int(fold_of_example.max()) + 1
    train_accuracy, test_accuracy, wrong = [], [], []
    for fold in range(fold_count):
        test = fold_of_example == fold
        model = train(pairs[~test], labels[~test], config)
        train_accuracy.append(accuracy(model, pairs[~test], labels[~test]))
        test_accuracy.append(accuracy(model, pairs[test], labels[test]))
        picked = model.pair_score(*pair_inputs(pairs[test, 0], pairs[test, 1])) > 0
        wrong.extend(np.flatnonzero(test)[picked != (labels[test] > 0.5)].tolist())
        if progress is not None:
            progress(fold + 1, fold_count)
    return CrossValidation(train_accuracy, test_accuracy, fold_of_example, sorted(wrong))
