"""The query stage: the functional part g_a of the tool in the trained feature field, and p1.

Decodes every Gaussian's latent into object- and part-level language features, scores them
against the text of the tool name and of g_a versus canonical negatives, keeps the tool's most
confident cluster, then the part's most confident cluster inside it (stages/geometry/locate.py).
Texts are encoded by the text side of the perception backend that made the field's teacher
features, which the masks artifact names (stages/perception/text_side.py).
Publishes p1, the tool's Gaussian subset (for the frame stage) and the relevance of every
Gaussian (for pictures and metrics).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipeline.api import Artifact, Output, StageInputError, stage
from stages.geometry.locate import LocateParams, NotLocated, locate_part, supported_tools
from stages.geometry.relevance import CANONICAL_NEGATIVES, LinearHeadFeatures


@dataclass(frozen=True)
class QueryParams:
    """Config section `query`."""

    threshold: float = 0.7
    """delta: part relevance (min-max normalised inside the tool) a Gaussian needs, in [0, 1]."""
    object_threshold: float = 0.65
    """Tool relevance a Gaussian needs to belong to the tool, in [0, 1]."""
    temperature: float = 0.05
    """Softmax temperature on the cosine similarities against the canonical negatives: the
    builtin head's own contrastive training temperature (data/perception/head.json,
    recipe.temperature), i.e. the similarity scale its embedding space was trained on. Its
    cosines to the right text are small (0.2-0.5, docs/results/parts.md), so a temperature
    set for CLIP-like or oracle features (0.5) leaves almost no Gaussian above the 0.65 tool
    threshold. Set it to your backend's scale (LERF/CLIP: 0.1-1)."""
    object_eps_m: float = 0.025
    """DBSCAN neighbourhood radius of the tool's Gaussians, metres. At 0.015 the sprayer's
    head (trigger and nozzle) was a cluster of its own, cut from the body by a 2 cm band of
    5 Gaussians, and the clutter drill's tool cluster held too little of its trigger; 0.025
    on the session-18 fields: LSR 17 -> 19 of 22, present tools kept 24 -> 25 of 25, absent
    ones rejected 90 -> 92 of 115 (docs/results/lsr.md)."""
    object_min_points: int = 10
    """DBSCAN core count of the tool's Gaussians."""
    part_eps_m: float = 0.02
    """DBSCAN neighbourhood radius of the part's Gaussians, metres."""
    part_min_points: int = 8
    """DBSCAN core count of the part's Gaussians (published: 15, for GPU splats with ~10x our
    Gaussians; a mug handle of our 30k-Gaussian fields has ~30)."""
    part_min_points_fallback: int = 4
    """Core count of a second try when no part cluster has part_min_points: a small part the
    views saw little has few Gaussians (the clutter drill's trigger: 7 of its tool's 1,329,
    the tool's most relevant one among them), and a part the first try finds is never re-clustered
    (docs/results/lsr.md, session 34). 0 or >= part_min_points: no second try."""
    min_opacity: float = 0.1
    """Gaussians less opaque than this are ignored (floaters), in [0, 1]."""
    cluster_score: Literal["sum", "mean", "max"] = "sum"
    """How a cluster's confidence is computed from its members' relevance."""
    object_ranking: Literal["vocabulary", "canonical"] = "vocabulary"
    """How the tool's clusters are ranked. "canonical": by their relevance against the
    canonical negatives (LERF). "vocabulary": against those and the names of the knowledge
    base's other tools, so the winner is the region that prefers this tool's name to every
    other tool's (a lying bottle in the clutter scene scored 0.8-0.9 against the canonical
    negatives for every tool name and won every query). The clusters' extent is the same."""
    verify_top_k: int = 2
    """With object_ranking = vocabulary: the chosen tool cluster's Gaussians vote for the
    nearest of the knowledge base's tool names; unless the query's tool is among the k most
    voted, it counts as absent (exit 2 naming the tools the scene supports). 0: off. On the
    7 benchmark scenes k = 2 keeps all 25 present tools and rejects 92 of the 115 absent
    ones (session-18 fields; on session-13 fields k = 1 kept 23 and rejected 102,
    docs/results/lsr.md)."""
    part_neighbours: int = 1
    """Part-level cosines of each tool Gaussian are averaged over its this many nearest tool
    Gaussians (itself included) before the relevance: a Gaussian's decoded feature is noisy,
    its neighbours' mean less so (the AUC of "bottle head" Gaussians against the rest of the
    bottle rises from 0.69 to 0.92 at 32; LSR changes stay within the retraining noise,
    docs/results/lsr.md). 1: off (published)."""
    part_temperature: float = 0.5
    """Softmax temperature of the part level (0: ``temperature``). The part relevance is
    min-max normalised inside the tool, so it needs no absolute scale and can keep LERF's
    0.5; at the object level's 0.05 the pairwise softmax saturates: every Gaussian of the
    tool whose cosine to the part's name beats the canonical negatives' by ~0.1 scores near
    1, and the part keeps 70-80 % of the tool (docs/results/lsr.md)."""
    part_peak_fraction: float = 0.0
    """> 0: p1 is the peak of the part relevance (weighted centroid of this fraction of the
    tool's most relevant Gaussians, snapped to one of them), the part cluster the one holding
    it; 0: p1 is the centroid of the most confident part cluster (published rule)."""
    p1_surface_m: float = 0.003
    """p1 snaps to the nearest part Gaussian within this distance of the part cluster's convex
    hull (its outer surface; the field also has Gaussians inside solid parts), metres; 0: the
    nearest part Gaussian of all (published)."""
    table_clearance_m: float = 0.005
    """Gaussians lower than this above the table plane (table frame z = 0) are the table or
    below it and never part of a tool, metres. Table Gaussians next to a tool take on its
    features in training (their pixels carry no feature target) and would join its cluster."""
    text_prompts: Literal["ensemble", "canonical"] = "ensemble"
    """How the tool's and the part's names become query vectors (the other tools' names too):
    "ensemble": the mean embedding of the name's phrases in the perception vocabulary
    (stages/perception/prompts.py; text-to-part retrieval among part names on held-out scenes
    0.884 -> 0.965, docs/results/parts.md); "canonical": the name's text alone ("drill
    button"). The canonical negatives are encoded as they are."""
    part_negatives: Literal["canonical", "siblings"] = "siblings"
    """Negatives of the part level: "canonical" (LERF: "object", "things", ...) or "siblings":
    those and the names of the tool's other parts in the perception vocabulary, so the part
    level picks, as the text-to-part retrieval does (among part names), the part whose name
    fits best. Benchmark LSR on the session-8 fields: 10/22 with either; with the ensemble
    text prompts 10/22 (siblings) and 9/22 (canonical), docs/results/lsr.md."""

    def __post_init__(self) -> None:
        for name in ("threshold", "object_threshold", "min_opacity", "part_peak_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"query.{name} must lie in [0, 1], got {getattr(self, name)}")
        if self.temperature <= 0 or self.object_eps_m <= 0 or self.part_eps_m <= 0:
            raise ValueError("query.temperature, object_eps_m and part_eps_m must be > 0")
        if self.part_temperature < 0:
            raise ValueError(f"query.part_temperature must be >= 0, got {self.part_temperature}")
        if self.part_neighbours < 1:
            raise ValueError(f"query.part_neighbours must be >= 1, got {self.part_neighbours}")
        if self.p1_surface_m < 0:
            raise ValueError(f"query.p1_surface_m must be >= 0, got {self.p1_surface_m}")
        if self.verify_top_k < 0:
            raise ValueError(f"query.verify_top_k must be >= 0, got {self.verify_top_k}")

    def locate(self) -> LocateParams:
        return LocateParams(temperature=self.temperature, object_threshold=self.object_threshold,
                            part_threshold=self.threshold, object_eps_m=self.object_eps_m,
                            object_min_points=self.object_min_points, part_eps_m=self.part_eps_m,
                            part_min_points=self.part_min_points,
                            part_min_points_fallback=self.part_min_points_fallback,
                            min_opacity=self.min_opacity,
                            cluster_score=self.cluster_score, verify_top_k=self.verify_top_k,
                            part_neighbours=self.part_neighbours,
                            part_temperature=self.part_temperature,
                            part_peak_fraction=self.part_peak_fraction,
                            p1_surface_m=self.p1_surface_m)


def _decoder_weights(splat: Artifact) -> dict[str, np.ndarray]:
    prefix = "decoder/"
    weights = {k[len(prefix):]: np.asarray(splat.arrays[k]) for k in splat.arrays
               if k.startswith(prefix)}
    if not weights:
        raise StageInputError("query: the splat artifact has no decoder/* weights; "
                              "rerun the splat stage")
    return weights


def _head_weights(weights: dict[str, np.ndarray], head: str) -> dict[str, np.ndarray]:
    """The decoder weights of the shared hidden layer and one head."""
    return {k: v for k, v in weights.items()
            if not k.startswith("heads.") or k.startswith(f"heads.{head}.")}


def factorised_heads(latents: np.ndarray, weights: dict[str, np.ndarray]
                     ) -> dict[str, LinearHeadFeatures] | None:
    """Heads of a decoder of the form relu(latents W_h^T + b_h) -> linear heads, kept
    factorised (LinearHeadFeatures), or None when the weights have any other layout.

    This mirrors stages.splatting.train.decode_features for that layout; a test checks that
    both give the same features, so a change of the decoder shows up there. A feature-gate
    column (split_gate) is dropped: the gate is a positive scale of a row, and relevance
    compares rows by cosine only.
    """
    from stages.splatting.train import split_gate

    heads = {k.split(".")[1] for k in weights if k.startswith("heads.")}
    expected = {"hidden.weight", "hidden.bias"} | {f"heads.{h}.{p}" for h in heads
                                                    for p in ("weight", "bias")}
    if set(weights) != expected:
        return None
    latents, _gate = split_gate(latents, weights["hidden.weight"].shape[1])
    hidden = np.maximum(latents @ weights["hidden.weight"].T + weights["hidden.bias"], 0.0)
    return {h: LinearHeadFeatures(hidden, weights[f"heads.{h}.weight"], weights[f"heads.{h}.bias"])
            for h in heads}


def _kb_tool_names() -> list[str]:
    from stages.language.knowledge import load_kb

    return sorted(load_kb().tools)


def _text_encoder(masks: Artifact):
    """The text encoder of the perception backend that made the field's teacher features."""
    from stages.perception.text_side import open_text_encoder

    record = masks.record.get("text_encoder")
    if record is None:
        raise StageInputError("query: the masks artifact does not name its text encoder; "
                              "rerun the masks stage")
    try:
        encode = open_text_encoder(record)
    except ValueError as exc:
        raise StageInputError(f"query: {exc} (the masks backend's text encoder)") from None
    dim, feature_dim = int(encode(["object"]).shape[-1]), masks.record.get("feature_dim")
    if feature_dim is not None and dim != int(feature_dim):
        raise StageInputError(f"query: the field was distilled from {feature_dim}-d features "
                              f"but the masks backend's text encoder ({record['kind']}) gives "
                              f"{dim}-d")
    return encode


def _part_ranks(found) -> np.ndarray:
    """int16 [M]: per tool Gaussian, 0 in the chosen part cluster, k in alternative k, else -1."""
    rank = np.full(len(found.object_index), -1, dtype=np.int16)
    position = {int(g): i for i, g in enumerate(found.object_index)}
    for k, index in enumerate([found.part_index] + [a[2] for a in found.alternatives]):
        rank[[position[int(g)] for g in index]] = k
    return rank


@stage(inputs=("splat", "klp", "masks"), params=QueryParams)
def query(splat: Artifact, klp: Artifact, masks: Artifact, params: QueryParams) -> Output:
    from stages.perception.prompts import name_embeddings, sibling_parts
    from stages.splatting.train import decode_features

    tool, g_a = klp.record["tool"], klp.record["g_a"]
    started = time.perf_counter()
    means = np.asarray(splat.arrays["means"], dtype=np.float64)
    latents = np.asarray(splat.arrays["latents"], dtype=np.float32)
    weights = _decoder_weights(splat)
    heads = sorted({k.split(".")[1] for k in weights if k.startswith("heads.")})
    if "object" not in heads or "part" not in heads:
        raise StageInputError(f"query: the splat decoder has heads {heads}; it needs 'object' "
                              f"and 'part' (train the splat with HSE features)")
    factorised = factorised_heads(latents, weights)
    if factorised is not None:       # one hidden layer + linear heads: no [N, 384] features
        object_features, part_features = factorised["object"], factorised["part"]
    else:                            # any other decoder: decode the object head for all
        object_features = decode_features(latents, _head_weights(weights, "object"))["object"]
        part_weights = _head_weights(weights, "part")

        def part_features(index: np.ndarray) -> np.ndarray:   # the part head for the tool only
            return decode_features(latents[index], part_weights)["part"]
    decoded_s = time.perf_counter() - started

    encode = _text_encoder(masks)

    def names(texts: list[str]) -> np.ndarray:
        return name_embeddings(texts, params.text_prompts, encode=encode)

    emb = np.concatenate([names([tool, g_a]), encode(list(CANONICAL_NEGATIVES))])
    other_tools = ([n for n in _kb_tool_names() if n != tool]
                   if params.object_ranking == "vocabulary" else [])
    other_emb = names(other_tools) if other_tools else None
    siblings = sibling_parts(tool, g_a) if params.part_negatives == "siblings" else []
    sibling_emb = names(siblings) if siblings else None
    opacity = np.asarray(splat.arrays["opacity_logits"]).reshape(-1)
    above_table = means[:, 2] >= params.table_clearance_m
    try:
        found = locate_part(means, object_features, part_features, emb[0], emb[1],
                            emb[2:], opacity, params.locate(), valid=above_table,
                            other_tool_embeddings=other_emb,
                            sibling_part_embeddings=sibling_emb)
    except NotLocated as exc:
        kb_tools = _kb_tool_names()
        supported = supported_tools(means, object_features, kb_tools, names(kb_tools), emb[2:],
                                    opacity, params.locate(), valid=above_table)
        listed = ", ".join(f"{n} ({k} Gaussians)" for n, k in supported) or "none"
        what = f"tool {tool!r}" if exc.level == "object" else f"part {g_a!r} of {tool!r}"
        raise StageInputError(f"query: {what} not found: {exc}; best score {exc.best_score:.3f}; "
                              f"tools the scene's relevance supports: {listed}") from None
    located_s = time.perf_counter() - started - decoded_s
    arrays = {
        "p1": found.p1,
        "object_index": found.object_index,
        "object_points": means[found.object_index],
        "part_index": found.part_index,
        "part_points": means[found.part_index],
        "object_relevance": found.object_relevance,
        "part_relevance": found.part_relevance,
        # the Gaussian at p1, for the "without local frame" ablation (frame from its normal)
        "p1_quat": np.asarray(splat.arrays["quats"])[found.p1_index],
        "p1_log_scales": np.asarray(splat.arrays["log_scales"])[found.p1_index],
        # the other part clusters, for the frame stage's feasibility check: p1 of each (row 0
        # is p1) and each tool Gaussian's cluster rank (0: the part, k: alternative k, -1: none)
        "part_candidates_p1": np.vstack([found.p1] + [a[0] for a in found.alternatives]),
        "object_part_rank": _part_ranks(found),
    }
    record = {
        "tool": tool, "g_a": g_a, "p1": found.p1.tolist(), "p1_index": found.p1_index,
        "n_gaussians": int(len(means)), "n_object": int(len(found.object_index)),
        "n_part": int(len(found.part_index)),
        "object_confidence": found.object_confidence, "part_confidence": found.part_confidence,
        "object_clusters": found.object_clusters, "part_clusters": found.part_clusters,
        "ranked_against_tools": other_tools,
        "object_centroid": means[found.object_index].mean(axis=0).tolist(),
        "decode_seconds": decoded_s, "locate_seconds": located_s,
    }
    return Output(arrays=arrays, record=record)
