"""Language relevance of per-Gaussian features against a text query (LERF / GraspSplats style)."""
from __future__ import annotations

import numpy as np

CANONICAL_NEGATIVES: tuple[str, ...] = ("object", "things", "stuff", "texture")
"""Canonical negative phrases of LERF; every query is scored against each of them."""


def _unit_rows(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=np.float32)
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    return x / np.maximum(norm, 1e-12)


def relevance(features: np.ndarray, positive: np.ndarray, negatives: np.ndarray,
              temperature: float = 0.1) -> np.ndarray:
    """Relevance of each feature row to a positive text embedding, in [0, 1].

    features:    [N, D] decoded language features, or LinearHeadFeatures (any norm; rows are
                 normalised here; an
                 all-zero row, e.g. background, has cosine 0 everywhere and
                 scores exactly 0.5).
    positive:    [D] query text embedding.
    negatives:   [K, D] canonical negative embeddings.
    temperature: softmax temperature on cosine similarities (unitless).
    returns      [N] float32: min over k of softmax([cos_q, cos_k] / T)[0], which equals
                 sigmoid((cos_q - max_k cos_k) / T).
    """
    cos = cosines(features, np.vstack([np.asarray(positive)[None, :], np.asarray(negatives)]))
    return relevance_of_cosines(cos, temperature)


def relevance_of_cosines(cos: np.ndarray, temperature: float) -> np.ndarray:
    """relevance() from cosines [N, 1 + K] (column 0: the query, then the negatives)."""
    margin = cos[:, 0] - cos[:, 1:].max(axis=1)
    return (1.0 / (1.0 + np.exp(-margin / temperature))).astype(np.float32)


def cosines(features, texts: np.ndarray) -> np.ndarray:
    """Cosines [N, K] of feature rows [N, D] (or LinearHeadFeatures) with text rows [K, D]."""
    text = _unit_rows(texts)
    if isinstance(features, LinearHeadFeatures):
        return features.cosine(text)
    feats = np.asarray(features, dtype=np.float32)
    # normalise the [N, K] products, not the [N, D] rows: one pass over the features
    norms = np.sqrt(np.einsum("nd,nd->n", feats, feats))
    return (feats @ text.T) / np.maximum(norms, 1e-12)[:, None]


def minmax_normalise(scores: np.ndarray) -> np.ndarray:
    """Scores [M] rescaled to [0, 1] inside the set (a constant set maps to zeros)."""
    scores = np.asarray(scores, dtype=np.float32)
    if scores.size == 0:
        return scores
    lo, hi = float(scores.min()), float(scores.max())
    if hi - lo < 1e-9:
        return np.zeros_like(scores)
    return (scores - lo) / (hi - lo)


class LinearHeadFeatures:
    """Decoded features F = hidden @ weight.T + bias [N, D], kept factorised.

    A splat decoder ends in a linear head, so the cosines relevance needs follow from the
    hidden layer without forming the [N, D] features: F t = hidden (W^T t) + b.t and
    |F_n|^2 = h_n^T (W^T W) h_n + 2 h_n . (W^T b) + b.b. For N = 50k, H = 64, D = 384 that is
    ~6x fewer flops and no 77 MB intermediate.

    hidden: [N, H] float; weight: [D, H]; bias: [D].
    """

    def __init__(self, hidden: np.ndarray, weight: np.ndarray, bias: np.ndarray):
        self.hidden = np.asarray(hidden, dtype=np.float32)
        self.weight = np.asarray(weight, dtype=np.float32)
        self.bias = np.asarray(bias, dtype=np.float32)

    def __len__(self) -> int:
        return len(self.hidden)

    def __getitem__(self, index) -> "LinearHeadFeatures":
        return LinearHeadFeatures(self.hidden[index], self.weight, self.bias)

    def dense(self) -> np.ndarray:
        """The features [N, D] themselves (float32)."""
        return self.hidden @ self.weight.T + self.bias

    def cosine(self, text_unit: np.ndarray) -> np.ndarray:
        """Cosines [N, K] of the features with unit text rows [K, D]."""
        text = np.asarray(text_unit, dtype=np.float32)
        dots = self.hidden @ (self.weight.T @ text.T) + self.bias @ text.T
        w64, b64 = self.weight.astype(np.float64), self.bias.astype(np.float64)
        gram = (w64.T @ w64).astype(np.float32)
        sq = np.einsum("nh,nh->n", self.hidden @ gram, self.hidden) \
            + 2.0 * (self.hidden @ (w64.T @ b64).astype(np.float32)) + float(b64 @ b64)
        return dots / np.sqrt(np.maximum(sq, 1e-24))[:, None]
