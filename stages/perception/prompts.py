"""Text side of a canonical object or part name: one unit vector per name.

"ensemble" (prompt ensembling, as CLIP's zero-shot classifiers do): the renormalised mean of
the unit embeddings of the name's phrases (`vocab.phrases_for`: its canonical text and
paraphrases). The builtin head is trained against all of a class's phrases at once (a
multi-positive softmax), so this mean is the direction it was pulled toward; the canonical
text alone is one sample of it. "canonical": the canonical text only ("drill button").
A name without a phrase list gets its canonical text and two generic templates.
"""
from __future__ import annotations

from typing import Callable, Literal

import numpy as np

TextPrompts = Literal["ensemble", "canonical"]


def name_embeddings(names: list[str], mode: TextPrompts = "ensemble",
                    encode: Callable[[list[str]], np.ndarray] | None = None) -> np.ndarray:
    """Canonical names (`drill_button`) -> float32 [n, D] unit rows.

    encode: texts -> unit rows [m, D] (default: the shipped MiniLM encoder).
    """
    from stages.perception.vocab import canonical_text, phrases_for

    if encode is None:
        from stages.language.text_encoder import encode_texts as encode
    if mode == "canonical" or not names:
        return np.asarray(encode([canonical_text(n) for n in names]), dtype=np.float32)
    if mode != "ensemble":
        raise ValueError(f"text prompts {mode!r}: expected 'ensemble' or 'canonical'")
    phrases = [phrases_for(n) for n in names]
    flat = encode([p for group in phrases for p in group])
    rows, start = [], 0
    for group in phrases:
        mean = np.asarray(flat[start:start + len(group)], dtype=np.float64).mean(axis=0)
        rows.append(mean / max(np.linalg.norm(mean), 1e-12))
        start += len(group)
    return np.asarray(rows, dtype=np.float32)


def sibling_parts(tool: str, part: str) -> list[str]:
    """The vocabulary's other part names of `tool` (`drill`, `drill_button` -> drill_body,
    drill_handle), sorted."""
    from stages.perception.vocab import OBJECT_PHRASES, PART_PHRASES, object_of

    objects = list(OBJECT_PHRASES)
    return sorted(n for n in PART_PHRASES if n != part and object_of(n, objects) == tool)
