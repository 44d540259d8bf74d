"""The text side of a perception backend: which encoder puts query texts into the space of a
masks artifact's features.

The masks stage records it (`text_encoder_record`), the query stage opens it from that record
(`open_text_encoder`), so a field distilled from CLIP features is queried with CLIP's text
encoder and a builtin field with MiniLM, whatever the query's own config says.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

TextEncoder = Callable[[list[str]], np.ndarray]
"""texts -> float32 [n, D] unit rows."""


def text_encoder_record(backend: str, clip_text: str | Path = "", tokenizer: str | Path = ""
                        ) -> dict:
    """JSON-able description of the text encoder matching `backend`'s features."""
    if backend == "onnx":
        return {"kind": "onnx_clip", "model": str(clip_text), "tokenizer": str(tokenizer)}
    # builtin and oracle features live in the MiniLM sentence space (the head's target)
    return {"kind": "minilm"}


def open_text_encoder(record: dict, n_threads: int = 1) -> TextEncoder:
    """The encoder a `text_encoder_record` describes; ValueError naming what is wrong."""
    kind = record.get("kind")
    if kind == "minilm":
        from stages.language.text_encoder import encode_texts

        return encode_texts
    if kind == "onnx_clip":
        from tokenizers import Tokenizer

        from stages.perception.onnx_backend import _session, encode_clip_text

        for what in ("model", "tokenizer"):
            if not record.get(what) or not Path(record[what]).exists():
                raise ValueError(f"the ONNX CLIP text {what} {record.get(what)!r} is missing")
        session = _session(record["model"], n_threads)
        tokenizer = Tokenizer.from_file(record["tokenizer"])
        return lambda texts: encode_clip_text(session, tokenizer, texts)
    raise ValueError(f"unknown text encoder {record!r}")
