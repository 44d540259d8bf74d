"""Name -> query vector: the phrase ensemble and the canonical text (stages/perception/prompts.py)."""
import numpy as np
import pytest

from stages.language.text_encoder import encode_texts
from stages.perception.prompts import name_embeddings
from stages.perception.vocab import phrases_for


def _letter_encoder(texts):
    """A deterministic stand-in text encoder: unit letter histograms (26-d)."""
    rows = np.zeros((len(texts), 26), dtype=np.float32)
    for i, t in enumerate(texts):
        for c in t.lower():
            if "a" <= c <= "z":
                rows[i, ord(c) - 97] += 1
    return rows / np.maximum(np.linalg.norm(rows, axis=1, keepdims=True), 1e-12)


def test_ensemble_is_the_renormalised_mean_of_the_phrase_embeddings():
    names = ["drill_button", "hammer", "a_name_without_phrases"]
    got = name_embeddings(names, "ensemble", encode=_letter_encoder)
    for row, name in zip(got, names):
        mean = _letter_encoder(phrases_for(name)).mean(axis=0)
        np.testing.assert_allclose(row, mean / np.linalg.norm(mean), atol=1e-6)
    assert len(phrases_for("drill_button")) >= 10   # many phrases, so the mean is not the text


def test_canonical_is_the_name_text_and_both_modes_give_unit_rows():
    canonical = name_embeddings(["spray_bottle_button"], "canonical")
    np.testing.assert_allclose(canonical, encode_texts(["spray bottle button"]), atol=1e-6)
    ensemble = name_embeddings(["spray_bottle_button", "drill"])
    np.testing.assert_allclose(np.linalg.norm(ensemble, axis=1), 1.0, atol=1e-5)
    assert float(ensemble[0] @ canonical[0]) < 0.999      # the paraphrases move it
    # a function phrase of the trigger is nearer the ensemble than the bare name
    phrase = encode_texts(["what you squeeze to spray"])[0]
    assert float(ensemble[0] @ phrase) > float(canonical[0] @ phrase)


def test_empty_and_unknown_mode():
    assert name_embeddings([], "ensemble").shape == (0, 384)
    with pytest.raises(ValueError, match="text prompts"):
        name_embeddings(["drill"], "clip80")


def test_sibling_parts_are_the_tools_other_parts_only():
    from stages.perception.prompts import sibling_parts

    assert sibling_parts("drill", "drill_button") == ["drill_body", "drill_handle"]
    # the longest object prefix decides: the spray bottle's parts are not the bottle's
    assert sibling_parts("bottle", "bottle_head") == ["bottle_body"]
    assert "bottle_head" not in sibling_parts("spray_bottle", "spray_bottle_button")
