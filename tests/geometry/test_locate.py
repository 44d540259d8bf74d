"""Hierarchical query on a synthetic labelled scene with synthetic text embeddings."""
import numpy as np
import pytest

from stages.geometry import synthetic
from stages.geometry.locate import LocateParams, NotLocated, locate_part, supported_tools

D = 384


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _scene(seed=0, noise=0.6):
    """A drill and a hammer on a table with features = label embedding + noise."""
    rng = np.random.default_rng(seed)
    words = ["drill", "hammer", "knife", "drill_button", "drill_body", "hammer_handle",
             "hammer_head", "table", "object", "things", "stuff", "texture"]
    emb = dict(zip(words, _unit(rng.normal(size=(len(words), D))).astype(np.float32)))
    # like image features, every region shares a generic "object" direction with the negatives
    generic = _unit(rng.normal(size=D))
    for w in ("object", "things", "stuff", "texture"):
        emb[w] = _unit(generic + 0.5 * emb[w]).astype(np.float32)
    drill = synthetic.drill(seed=seed)
    hammer = synthetic.hammer(seed=seed)
    for tool in (drill, hammer):                          # ~1 Gaussian per 10 mm^2, like a splat
        tool["points"], tool["part"] = tool["points"][::4], tool["part"][::4]
    hammer_pts = hammer["points"] + np.array([0.3, 0.0, 0.0])
    table = np.column_stack([rng.uniform(-0.4, 0.6, 6000), rng.uniform(-0.4, 0.4, 6000),
                             rng.normal(0, 5e-4, 6000)])
    means = np.vstack([drill["points"], hammer_pts, table])
    obj = (["drill"] * len(drill["points"]) + ["hammer"] * len(hammer_pts)
           + ["table"] * len(table))
    part = ([("drill_button" if f else "drill_body") for f in drill["part"]]
            + [("hammer_handle" if f else "hammer_head") for f in hammer["part"]]
            + ["table"] * len(table))
    def feats(labels):
        base = np.stack([emb[l] for l in labels]) + 0.4 * generic
        return _unit(base + noise * rng.normal(size=base.shape) / np.sqrt(D)).astype(np.float32)
    negatives = np.stack([emb[w] for w in ("object", "things", "stuff", "texture")])
    return dict(means=means, obj_feat=feats(obj), part_feat=feats(part), emb=emb,
                negatives=negatives, obj=np.array(obj), part=np.array(part), drill=drill)


@pytest.fixture(scope="module")
def scene():
    return _scene()


def test_p1_lands_on_the_trigger(scene):
    emb = scene["emb"]
    found = locate_part(scene["means"], scene["obj_feat"], scene["part_feat"], emb["drill"],
                        emb["drill_button"], scene["negatives"])
    trigger = scene["means"][scene["part"] == "drill_button"]
    assert np.min(np.linalg.norm(trigger - found.p1, axis=1)) < 0.005
    assert np.mean(scene["obj"][found.object_index] == "drill") > 0.99
    assert np.mean(scene["part"][found.part_index] == "drill_button") > 0.9
    assert found.object_relevance.shape == (len(scene["means"]),)


def test_part_of_the_other_tool(scene):
    emb = scene["emb"]
    found = locate_part(scene["means"], scene["obj_feat"], scene["part_feat"], emb["hammer"],
                        emb["hammer_handle"], scene["negatives"])
    assert scene["part"][found.p1_index] == "hammer_handle"


def test_absent_tool_raises_with_best_score_and_supported_names(scene):
    emb = scene["emb"]
    with pytest.raises(NotLocated) as err:
        locate_part(scene["means"], scene["obj_feat"], scene["part_feat"], emb["knife"],
                    emb["drill_button"], scene["negatives"])
    assert err.value.level == "object" and err.value.best_score < 0.65
    names = ["drill", "hammer", "knife"]
    supported = supported_tools(scene["means"], scene["obj_feat"], names,
                                np.stack([emb[n] for n in names]), scene["negatives"])
    assert [n for n, _ in supported] and {n for n, _ in supported} == {"drill", "hammer"}


def test_transparent_gaussians_are_ignored(scene):
    emb = scene["emb"]
    logits = np.where(scene["obj"] == "drill", -10.0, 5.0)       # the drill is all floaters
    with pytest.raises(NotLocated):
        locate_part(scene["means"], scene["obj_feat"], scene["part_feat"], emb["drill"],
                    emb["drill_button"], scene["negatives"], opacity_logits=logits)


def test_factorised_head_gives_the_dense_relevance():
    from stages.geometry.relevance import LinearHeadFeatures, relevance

    rng = np.random.default_rng(4)
    hidden = np.maximum(rng.normal(size=(500, 32)), 0).astype(np.float32)
    feats = LinearHeadFeatures(hidden, rng.normal(size=(D, 32)), rng.normal(size=D) * 0.1)
    text = _unit(rng.normal(size=(5, D)))
    np.testing.assert_allclose(relevance(feats, text[0], text[1:]),
                               relevance(feats.dense(), text[0], text[1:]), atol=2e-5)
    # float32 matmuls of a row block and of all rows may sum in different orders
    np.testing.assert_allclose(feats[10:20].dense(), feats.dense()[10:20], rtol=1e-5, atol=1e-5)


def test_table_gaussians_with_bled_tool_features_are_kept_out(scene):
    """Table Gaussians round a tool take on its features in training; valid= drops them."""
    emb = scene["emb"]
    rng = np.random.default_rng(9)
    ring = np.column_stack([rng.uniform(-0.15, 0.15, 3000), rng.uniform(-0.15, 0.15, 3000),
                            rng.normal(0, 5e-4, 3000)])
    means = np.vstack([scene["means"], ring])
    bled = np.repeat(scene["obj_feat"][scene["obj"] == "drill"][:1], len(ring), axis=0)
    obj_feat = np.vstack([scene["obj_feat"], bled])
    part_feat = np.vstack([scene["part_feat"], np.repeat(scene["part_feat"][:1], len(ring), 0)])
    args = (means, obj_feat, part_feat, emb["drill"], emb["drill_button"], scene["negatives"])
    merged = locate_part(*args)
    assert np.sum(merged.object_index >= len(scene["means"])) > 1000       # the table joined
    clean = locate_part(*args, valid=means[:, 2] >= 0.005)
    assert not np.any(clean.object_index >= len(scene["means"]))
    trigger = scene["means"][scene["part"] == "drill_button"]
    assert np.min(np.linalg.norm(trigger - clean.p1, axis=1)) < 0.005


def test_vocabulary_ranking_keeps_a_region_unlike_the_negatives_from_winning(scene):
    """A large region whose features are unlike every canonical negative scores high for any
    query (LERF relevance is only relative to the negatives); ranked against the other tools'
    names as well, the tool that prefers the queried name wins."""
    emb = scene["emb"]
    rng = np.random.default_rng(11)
    n_blob = int(1.5 * np.sum(scene["obj"] == "drill"))
    blob = np.column_stack([rng.uniform(-0.35, -0.25, n_blob), rng.uniform(-0.05, 0.05, n_blob),
                            rng.uniform(0.01, 0.06, n_blob)])
    generic = scene["negatives"].mean(axis=0)
    blob_feat = _unit(emb["knife"] - generic / np.linalg.norm(generic)
                      + 0.3 * rng.normal(size=(n_blob, D)) / np.sqrt(D)).astype(np.float32)
    means = np.vstack([scene["means"], blob])
    obj_feat = np.vstack([scene["obj_feat"], blob_feat])
    part_feat = np.vstack([scene["part_feat"], blob_feat])
    args = (means, obj_feat, part_feat, emb["drill"], emb["drill_button"], scene["negatives"])
    canonical = locate_part(*args)
    assert np.all(canonical.object_index >= len(scene["means"]))          # the blob won
    ranked = locate_part(*args, other_tool_embeddings=np.stack([emb["hammer"], emb["knife"]]))
    assert np.mean(scene["obj"][ranked.object_index[ranked.object_index < len(scene["means"])]]
                   == "drill") > 0.99
    assert np.all(ranked.object_index < len(scene["means"]))
    trigger = scene["means"][scene["part"] == "drill_button"]
    assert np.min(np.linalg.norm(trigger - ranked.p1, axis=1)) < 0.005


def test_a_cluster_that_votes_for_another_tool_is_not_the_tool(scene):
    """A name near the hammer's ("mallet") finds the hammer's cluster by relevance; its
    Gaussians vote for "hammer", so with the vote check the mallet is absent."""
    from dataclasses import replace

    from stages.geometry.locate import LocateParams, tool_votes

    emb = scene["emb"]
    rng = np.random.default_rng(5)
    mallet = _unit(emb["hammer"] + 0.5 * _unit(rng.normal(size=D))).astype(np.float32)
    others = np.stack([emb["drill"], emb["hammer"], emb["knife"]])
    args = (scene["means"], scene["obj_feat"], scene["part_feat"], mallet, emb["hammer_handle"],
            scene["negatives"])
    unchecked = locate_part(*args, params=replace(LocateParams(), verify_top_k=0),
                            other_tool_embeddings=others)
    assert np.mean(scene["obj"][unchecked.object_index] == "hammer") > 0.99
    share = tool_votes(scene["obj_feat"], unchecked.object_index,
                       np.vstack([mallet[None], others]))
    assert np.argmax(share) == 2 and share.sum() == pytest.approx(1.0)
    with pytest.raises(NotLocated) as err:
        locate_part(*args, params=replace(LocateParams(), verify_top_k=1),
                    other_tool_embeddings=others)
    assert err.value.level == "object" and "another tool" in str(err.value)
    # the tool that is there passes the same check
    found = locate_part(scene["means"], scene["obj_feat"], scene["part_feat"], emb["drill"],
                        emb["drill_button"], scene["negatives"],
                        params=replace(LocateParams(), verify_top_k=1),
                        other_tool_embeddings=np.stack([emb["hammer"], emb["knife"]]))
    assert np.mean(scene["obj"][found.object_index] == "drill") > 0.99


def _top_purity(found, scene, part, fraction=0.05):
    """Share of the tool's top `fraction` part-relevance Gaussians that lie on `part`."""
    index = found.object_index
    top = index[np.argsort(-found.part_relevance[index])[:max(3, int(fraction * len(index)))]]
    return float(np.mean(scene["part"][top] == part))


def test_neighbour_averaging_denoises_part_features_and_the_peak_finds_the_trigger():
    from stages.geometry.locate import LocateParams, neighbourhood_mean

    noisy = _scene(seed=1)
    rng = np.random.default_rng(1)      # part features: per-Gaussian noise far above the signal
    noisy["part_feat"] = _unit(noisy["part_feat"] + 4.0 * rng.normal(
        size=noisy["part_feat"].shape) / np.sqrt(D)).astype(np.float32)
    emb = noisy["emb"]
    args = (noisy["means"], noisy["obj_feat"], noisy["part_feat"], emb["drill"],
            emb["drill_button"], noisy["negatives"])
    raw = locate_part(*args, params=LocateParams(part_neighbours=1, part_threshold=0.4))
    averaged = locate_part(*args, params=LocateParams(part_neighbours=16, part_threshold=0.4,
                                                      part_peak_fraction=0.05))
    assert _top_purity(averaged, noisy, "drill_button") > _top_purity(raw, noisy, "drill_button")
    assert noisy["part"][averaged.p1_index] == "drill_button"
    assert averaged.p1_index in set(averaged.part_index)
    # the average of a point's k nearest values; k = 1 returns the values unchanged
    pts = np.array([[0.0, 0, 0], [0.001, 0, 0], [1.0, 0, 0]])
    vals = np.array([[1.0], [3.0], [10.0]])
    np.testing.assert_allclose(neighbourhood_mean(pts, vals, 2), [[2.0], [2.0], [6.5]])
    assert neighbourhood_mean(pts, vals, 1) is vals



def test_a_saturated_part_softmax_keeps_the_whole_tool_and_the_part_temperature_does_not():
    """Body features that lean towards the part's name (as a tool's parts do in the learned
    space) beat the negatives by a margin: at the object level's temperature the pairwise
    softmax is ~1 on the whole tool, min-max then keeps most of it as "the part"."""
    from stages.geometry.locate import LocateParams

    s = _scene(seed=2)
    emb, body = s["emb"], s["part"] == "drill_body"
    lean = _unit(s["part_feat"][body] + 0.9 * emb["drill_button"]).astype(np.float32)
    s["part_feat"] = s["part_feat"].copy()
    s["part_feat"][body] = lean
    args = (s["means"], s["obj_feat"], s["part_feat"], emb["drill"], emb["drill_button"],
            s["negatives"])
    saturated = locate_part(*args, params=LocateParams(temperature=0.05))
    graded = locate_part(*args, params=LocateParams(temperature=0.05, part_temperature=0.5))
    on_button = lambda f: float(np.mean(s["part"][f.part_index] == "drill_button"))  # noqa: E731
    assert on_button(saturated) < 0.5 < 0.9 < on_button(graded)
    np.testing.assert_array_equal(graded.object_index, saturated.object_index)  # object level as is


def test_sibling_part_names_keep_the_part_cluster_off_a_part_that_fits_them_better(scene):
    """Body features that lean toward the trigger's name but fit the body's name better: the
    canonical negatives alone let the body into the part set (and p1 onto it); with the
    tool's other part names as negatives the part level keeps only the trigger."""
    emb = scene["emb"]
    rng = np.random.default_rng(5)
    body = scene["part"] == "drill_body"
    part_feat = scene["part_feat"].copy()
    lean = _unit(0.75 * emb["drill_button"] + 0.9 * emb["drill_body"])
    part_feat[body] = _unit(lean + 0.3 * rng.normal(size=(int(body.sum()), D)) / np.sqrt(D))
    args = (scene["means"], scene["obj_feat"], part_feat, emb["drill"], emb["drill_button"],
            scene["negatives"])
    trigger = scene["means"][scene["part"] == "drill_button"]

    def on_trigger(found):
        return float(np.mean(scene["part"][found.part_index] == "drill_button"))

    canonical = locate_part(*args)
    with_siblings = locate_part(*args, sibling_part_embeddings=emb["drill_body"][None, :])
    assert on_trigger(canonical) < 0.5
    assert on_trigger(with_siblings) > 0.95
    assert np.min(np.linalg.norm(trigger - with_siblings.p1, axis=1)) < 0.005


def test_p1_snaps_to_the_parts_outer_surface_not_a_gaussian_inside_it():
    """A solid part (a field has Gaussians inside it too): its centroid's nearest Gaussian is
    an interior one; the snap takes the nearest one on the part's convex hull instead."""
    from dataclasses import replace

    from stages.geometry.locate import LocateParams, surface_index

    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2 * np.pi, 3000)
    shell = np.column_stack([0.03 * np.cos(a), 0.03 * np.sin(a), rng.uniform(0, 0.1, 3000)])
    core = np.column_stack([rng.normal(0, 0.004, (300, 2)), rng.uniform(0, 0.1, 300)])
    pts = np.vstack([shell, core])
    on = surface_index(pts, 0.003)
    assert np.isin(np.arange(3000), on).mean() > 0.99            # the shell is
    mid_core = 3000 + np.flatnonzero((core[:, 2] > 0.01) & (core[:, 2] < 0.09))
    assert not np.isin(mid_core, on).any()          # no core point off the end caps is on it
    # the whole point set is one tool whose part is everything: p1 lands on the shell
    feats = np.tile(_unit(np.ones(D)).astype(np.float32), (len(pts), 1))
    neg = _unit(rng.normal(size=(4, D))).astype(np.float32)
    text = feats[0] + 0.0
    base = LocateParams(temperature=0.5, object_threshold=0.0, part_threshold=0.0,
                        part_eps_m=0.05, object_eps_m=0.05, verify_top_k=0)
    near = locate_part(pts, feats, feats, text, text, neg, params=replace(base, p1_surface_m=0.0))
    surf = locate_part(pts, feats, feats, text, text, neg, params=base)
    radius = lambda p: float(np.hypot(p[0], p[1]))   # noqa: E731
    assert radius(near.p1) < 0.015                   # an interior Gaussian (published snap)
    assert abs(radius(surf.p1) - 0.03) < 1e-6       # on the surface


def test_a_trigger_seen_by_few_gaussians_is_found_by_the_second_core_count(scene):
    """Six trigger Gaussians are fewer than the core count of 8; the fallback of 4 finds them,
    and a part the first try finds keeps its cluster."""
    emb = scene["emb"]
    trigger = np.flatnonzero(scene["part"] == "drill_button")
    centre = scene["means"][trigger].mean(0)
    kept = trigger[np.argsort(np.linalg.norm(scene["means"][trigger] - centre, axis=1))[:6]]
    keep = np.ones(len(scene["means"]), bool)
    keep[np.setdiff1d(trigger, kept)] = False
    args = (scene["means"][keep], scene["obj_feat"][keep], scene["part_feat"][keep], emb["drill"],
            emb["drill_button"], scene["negatives"])
    with pytest.raises(NotLocated) as err:
        locate_part(*args, params=LocateParams(part_min_points=8, part_min_points_fallback=0))
    assert err.value.level == "part"
    found = locate_part(*args, params=LocateParams(part_min_points=8, part_min_points_fallback=4))
    assert np.min(np.linalg.norm(scene["means"][kept] - found.p1, axis=1)) < 0.005
    whole = (scene["means"], scene["obj_feat"], scene["part_feat"], emb["drill"],
             emb["drill_button"], scene["negatives"])
    first = locate_part(*whole, params=LocateParams(part_min_points_fallback=0))
    second = locate_part(*whole, params=LocateParams(part_min_points_fallback=4))
    np.testing.assert_array_equal(first.part_index, second.part_index)
