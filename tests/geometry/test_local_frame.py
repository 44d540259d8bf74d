"""Every (kappa, tau) frame rule on synthetic tools with known axes."""
import numpy as np
import pytest

from stages.geometry import synthetic
from stages.geometry.local_frame import FRAME_RULES, FrameFitParams, local_frame, normal_frame


def _deg(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def _frame(kappa, tau, tool, p1=None, params=FrameFitParams()):
    return local_frame(kappa, tau, tool["points"], tool["points"][tool["part"]],
                       tool["p1"] if p1 is None else p1, params=params).world_from_local


def _assert_rotation(rot):
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)
    assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-9)


DOWN = np.array([0, 0, -1.0])


def test_rules_cover_the_eight_rows():
    assert len(FRAME_RULES) == 8


def test_hold_rod_z_is_gravity_y_is_rod_axis_towards_head():
    tool = synthetic.hammer()
    rot = _frame("hold", "rod", tool)
    _assert_rotation(rot)
    assert _deg(rot[:, 2], DOWN) < 1
    assert _deg(rot[:, 1], tool["handle_axis"]) < 3


def test_hold_lying_rod_takes_p1_at_its_top_not_at_a_stray_point_above():
    """Held from above, p1 moves to the rod's top over the queried point; one stray point
    1 cm above the top (a floating Gaussian) does not decide it, unless top_percentile is
    100 (the highest point)."""
    from stages.geometry.local_frame import FrameFitParams

    rng = np.random.default_rng(3)
    radius = 0.014
    rod = synthetic.cylinder_surface(rng, [0.0, 0.0, radius], [1.0, 0.0, 0.0], radius, 0.15)
    p1 = rod[np.argmin(np.abs(rod[:, 0]) + np.abs(rod[:, 2] - radius))]   # on its side
    stray = np.array([[0.003, 0.002, 2 * radius + 0.010]])
    points = np.vstack([rod, stray])
    fitted = local_frame("hold", "rod", points, points, p1)
    assert fitted.z_rule == "gravity"
    assert abs(fitted.p1[2] - 2 * radius) < 0.002               # the top, not the stray
    # a lower percentile stays on the rod's ridge (within a quarter neighbourhood across it)
    # instead of sliding down the flank the query came from (was: 12 mm down it at 60)
    wide = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.02], [1.0, 0.0, 0.0], 0.02, 0.15)
    side = wide[np.argmin(np.abs(wide[:, 0]) + np.abs(wide[:, 1] + 0.02))]
    low = local_frame("hold", "rod", wide, wide, side, params=FrameFitParams(top_percentile=60.0))
    assert abs(low.p1[1]) <= 0.0055 and low.p1[2] > 0.039
    highest = local_frame("hold", "rod", points, points, p1,
                          params=FrameFitParams(top_percentile=100.0))
    assert np.allclose(highest.p1, stray[0])
    # without the centroid rule p1 goes to the middle of the part's extent along the rod (the
    # queried point, a centroid snapped to any surface Gaussian, lies 2.8 cm along it here),
    # and stays there: the ridge point at the percentile may lie anywhere within 2 cm along it
    part = wide[(wide[:, 0] >= -0.02) & (wide[:, 0] <= 0.04)]
    queried = part[np.argmin(np.abs(part[:, 0] + 0.018) + np.abs(part[:, 1] + 0.02))]
    middle = 0.5 * sum(np.percentile(part[:, 0], [5, 95]))
    kept = local_frame("hold", "rod", wide, part, queried,
                       params=FrameFitParams(lying_hold_toward_centroid=False))
    assert abs(kept.p1[0] - middle) < 0.004 and kept.p1[2] > 0.039


def test_hold_handle_z_radial_on_top_and_on_the_side():
    tool = synthetic.hammer()
    rot = _frame("hold", "handle", tool)
    _assert_rotation(rot)
    assert _deg(rot[:, 2], DOWN) < 5
    assert _deg(rot[:, 1], tool["handle_axis"]) < 3
    # p1 on the side of the handle: the published rule points z horizontally into it ...
    side = np.cross(np.array([0, 0, 1.0]), tool["handle_axis"])
    p1_side = tool["handle_centre"] - 0.03 * tool["handle_axis"] + tool["radius_m"] * side
    published = FrameFitParams(lying_handle_from_above=False)
    rot = _frame("hold", "handle", tool, p1=p1_side, params=published)
    assert _deg(rot[:, 2], -side) < 5
    # ... which for a handle lying on the table sends the hand along the table top; by
    # default p1 moves onto the handle's top and the hand comes from above
    fitted = local_frame("hold", "handle", tool["points"], tool["points"][tool["part"]], p1_side)
    assert _deg(fitted.world_from_local[:, 2], DOWN) < 5
    assert fitted.p1[2] > p1_side[2] + 0.5 * tool["radius_m"]


def test_a_lying_handle_of_two_grips_is_taken_from_above_at_their_middle():
    """A pair of pliers' handle: two grips side by side with a gap between them, one seen by
    more points. The median crossing lies on the better-seen grip, and the radial there leans
    far off the vertical; the hold instead takes the middle of the pair at the grips' top,
    and the hand comes straight down (the table scoop), as for a round handle."""
    rng = np.random.default_rng(5)
    radius = 0.007
    grip_a = synthetic.cylinder_surface(rng, [-0.06, 0.013, radius], [1.0, 0.0, 0.0], radius, 0.12)
    grip_b = synthetic.cylinder_surface(rng, [-0.06, -0.013, radius], [1.0, 0.0, 0.0], radius, 0.12)
    handle = np.vstack([grip_a, grip_b[::2]])        # grip b seen by half as many points
    queried = grip_a[np.argmin(np.abs(grip_a[:, 0] + 0.06) + np.abs(grip_a[:, 2] - radius))]
    fitted = local_frame("hold", "handle", handle, handle, queried,
                         params=FrameFitParams(lying_hold_toward_centroid=False))
    assert fitted.z_rule == "radial"
    assert _deg(fitted.world_from_local[:, 2], DOWN) < 2
    assert abs(fitted.p1[1]) < 0.003                          # between the grips
    assert fitted.p1[2] > 1.6 * radius                        # at their top
    # one round handle keeps its p1 on a point of its ridge
    rod = local_frame("hold", "handle", grip_a, grip_a, queried,
                      params=FrameFitParams(lying_hold_toward_centroid=False))
    assert np.any(np.all(np.isclose(grip_a, rod.p1), axis=1))
    assert abs(rod.p1[1] - 0.013) < 0.004 and _deg(rod.world_from_local[:, 2], DOWN) < 5


def test_hold_standing_rod_keeps_the_hand_upright():
    """Held from the side by its upper half (a part above the tool's centroid), a standing
    rod still gets y up: the hand is not turned upside down."""
    rng = np.random.default_rng(2)
    rod = synthetic.cylinder_surface(rng, [0.2, -0.1, 0.12], [0, 0, 1], 0.015, 0.2)
    base = synthetic.cylinder_surface(rng, [0.2, -0.1, 0.01], [0, 0, 1], 0.06, 0.02)
    points = np.vstack([rod, base])
    upper = rod[rod[:, 2] > 0.14]
    p1 = np.array([0.2 + 0.015, -0.1, 0.18])                 # on the rod's side, high up
    fitted = local_frame("hold", "rod", points, upper, p1)
    assert fitted.z_rule == "radial_standing"
    assert _deg(fitted.world_from_local[:, 1], [0, 0, 1.0]) < 5
    assert _deg(fitted.world_from_local[:, 2], [-1.0, 0, 0]) < 10   # into the rod


@pytest.mark.parametrize("lean_deg, upright", [(12.0, True), (30.0, False)])
def test_hold_standing_rod_takes_the_table_normal_when_nearly_upright(lean_deg, upright):
    """A body standing on its base stands along the table normal: a fitted axis within
    upright_rod_deg of it (here a rod whose points lean, as a noisy fit does) becomes the
    normal; a rod leaning further keeps its own axis, and 0 turns the rule off."""
    from stages.geometry.local_frame import FrameFitParams

    rng = np.random.default_rng(5)
    a = np.radians(lean_deg)
    axis = np.array([np.sin(a), 0.0, np.cos(a)])
    rod = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.1], axis, 0.03, 0.18)
    p1 = rod[np.argmin(rod[:, 0])]                        # on its -x side
    fitted = local_frame("hold", "rod", rod, rod, p1)
    y = fitted.world_from_local[:, 1]
    assert fitted.z_rule == "radial_standing"
    if upright:
        assert _deg(y, [0, 0, 1.0]) < 1 and fitted.notes.get("upright_rod")
        off = local_frame("hold", "rod", rod, rod, p1, params=FrameFitParams(upright_rod_deg=0))
        assert _deg(off.world_from_local[:, 1], axis) < 3
    else:
        assert _deg(y, axis) < 3 and not fitted.notes.get("upright_rod")


def test_hold_knob_and_open_knob_point_into_the_bottle():
    tool = synthetic.bottle()
    for kappa in ("hold", "open"):
        rot = _frame(kappa, "knob", tool)
        _assert_rotation(rot)
        assert _deg(rot[:, 2], -tool["rotation_axis"]) < 5, kappa
        assert abs(_deg(rot[:, 1], tool["rotation_axis"]) - 90) < 5


def test_open_knob_takes_p1_on_the_axis_at_the_caps_outer_face():
    tool = synthetic.bottle()
    on_side = np.array([0.2 + 0.016, -0.1, 0.22])          # a Gaussian on the cap's side
    moved = local_frame("open", "knob", tool["points"], tool["points"][tool["part"]], on_side)
    axis_point = np.array([0.2, -0.1])
    assert np.linalg.norm(moved.p1[:2] - axis_point) < 0.002     # on the rotation axis
    assert abs(moved.p1[2] - tool["p1"][2]) < 0.003               # at the cap's top
    kept = local_frame("open", "knob", tool["points"], tool["points"][tool["part"]], on_side,
                       params=FrameFitParams(open_at_centre=False))
    np.testing.assert_array_equal(kept.p1, on_side)


def test_hold_surface_thin_slab_from_above_along_the_blade():
    tool = synthetic.knife()
    rot = _frame("hold", "surface", tool)
    _assert_rotation(rot)
    assert _deg(rot[:, 2], -tool["surface_normal"]) < 3
    # y is the blade's long axis, towards the tool's centroid (the handle side)
    assert _deg(rot[:, 1], -tool["long_axis"]) < 5


def test_press_handle_z_forward_y_up():
    tool = synthetic.drill()
    rot = _frame("press", "handle", tool)
    _assert_rotation(rot)
    assert _deg(rot[:, 2], tool["forward_axis"]) < 5
    assert _deg(rot[:, 1], tool["handle_axis"]) < 5


def test_press_handle_forward_sign_follows_the_tool_when_rotated():
    for yaw_rad in (0.0, 2.0, -2.8):
        tool = synthetic.drill(yaw_rad=yaw_rad, seed=3)
        rot = _frame("press", "handle", tool)
        assert _deg(rot[:, 2], tool["forward_axis"]) < 5, yaw_rad


def test_press_p1_moves_to_the_trigger_face_on_the_mid_plane():
    """A trigger cluster that leans to one side and runs back into the grip, queried at a
    side Gaussian: p1 goes to the trigger's front face, on the tool's plane of symmetry."""
    from stages.geometry.local_frame import FrameFitParams

    yaw_rad = -0.7
    tool = synthetic.drill(yaw_rad=yaw_rad, seed=4)
    fwd = tool["forward_axis"]
    side = np.cross(np.array([0, 0, 1.0]), fwd)
    points, trigger = tool["points"], tool["part"]
    rel = points - np.array([0, 0, 0.13])
    one_side = trigger & (rel @ side > -0.002)
    behind = ~trigger & (np.abs(rel[:, 2]) < 0.01) & (rel @ fwd > 0.0) & (rel @ side > 0.0)
    part = points[one_side | behind]
    p1_side = np.array([0, 0, 0.13]) + 0.027 * fwd + 0.008 * side       # the trigger's side
    fitted = local_frame("press", "handle", points, part, p1_side)
    face_centre = tool["p1"]                                           # front face, mid-plane
    offset = fitted.p1 - face_centre
    assert abs(offset @ side) < 0.002
    assert abs(offset @ fwd) < 0.005 and abs(offset[2]) < 0.005
    assert np.linalg.norm(p1_side - face_centre) > 0.009
    kept = local_frame("press", "handle", points, part, p1_side,
                       params=FrameFitParams(press_face_fraction=0.0))
    np.testing.assert_array_equal(kept.p1, p1_side)


def test_click_surface_z_into_the_button_y_along_the_mouse():
    tool = synthetic.mouse()
    rot = _frame("click", "surface", tool)
    _assert_rotation(rot)
    assert _deg(rot[:, 2], DOWN) < 3
    assert min(_deg(rot[:, 1], tool["long_axis"]), _deg(rot[:, 1], -tool["long_axis"])) < 5


def test_click_surface_moves_p1_to_the_buttons_middle_not_where_the_views_saw_most():
    tool = synthetic.mouse()
    points, part = tool["points"], tool["part"]
    axis = tool["long_axis"]
    across = np.cross([0, 0, 1.0], axis)
    rng = np.random.default_rng(3)
    # the button's front-left corner seen densely, and three Gaussians floating 7 mm over it
    corner = tool["p1"] + 0.012 * axis + 0.02 * across
    dense = corner + rng.uniform(-0.004, 0.004, (600, 3)) * [1, 1, 0]
    stray = corner + np.array([[0, 0, 0.007], [0.002, 0, 0.008], [0, 0.002, 0.007]])
    points = np.vstack([points, dense, stray])
    part_points = np.vstack([points[:len(part)][part], dense, stray])
    p1_queried = part_points.mean(axis=0)          # the centroid, pulled to that corner
    assert np.linalg.norm(p1_queried - tool["p1"]) > 0.008
    moved = local_frame("click", "surface", points, part_points, p1_queried)
    assert np.linalg.norm(moved.p1 - tool["p1"]) < 0.005
    assert abs(moved.p1[2] - 0.04) < 0.002                 # on the top, not on a stray
    kept = local_frame("click", "surface", points, part_points, p1_queried,
                       params=FrameFitParams(click_centre=False))
    np.testing.assert_array_equal(kept.p1, p1_queried)


def test_click_rod_z_radial_into_the_body_y_along_it():
    tool = synthetic.flashlight()
    rot = _frame("click", "rod", tool)
    _assert_rotation(rot)
    assert _deg(rot[:, 2], DOWN) < 5
    assert min(_deg(rot[:, 1], tool["rod_axis"]), _deg(rot[:, 1], -tool["rod_axis"])) < 5


def test_frames_are_deterministic():
    tool = synthetic.drill()
    np.testing.assert_array_equal(_frame("press", "handle", tool), _frame("press", "handle", tool))


def test_unknown_row_is_refused():
    tool = synthetic.hammer()
    with pytest.raises(ValueError, match="no local-frame rule"):
        _frame("open", "surface", tool)


def test_normal_frame_uses_the_gaussian_shortest_axis():
    means = np.array([[0.0, 0, 0.05], [1.0, 1, 1]])
    quats = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])       # identity
    log_scales = np.log(np.array([[0.01, 0.01, 0.001], [0.01, 0.01, 0.01]]))
    rot = normal_frame(np.array([0, 0, 0.05]), means, quats, log_scales,
                       object_centroid=np.array([0, 0, 0.0]))
    _assert_rotation(rot)
    assert _deg(rot[:, 2], DOWN) < 1e-6


def test_press_handle_on_a_drill_lying_on_its_side():
    tool = synthetic.drill(yaw_rad=0.0, seed=2)
    # turn it onto its side about the forward axis, then yaw it; lift onto the table
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    roll = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    rot = synthetic.yaw(0.9) @ roll
    pts = tool["points"] @ rot.T
    lift = np.array([0, 0, -pts[:, 2].min()])
    lying = dict(tool, points=pts + lift, p1=rot @ tool["p1"] + lift)
    frame = _frame("press", "handle", lying)
    _assert_rotation(frame)
    assert _deg(frame[:, 2], rot @ tool["forward_axis"]) < 20
    assert _deg(frame[:, 1], rot @ tool["handle_axis"]) < 20


def test_top_down_rows_move_p1_to_the_top_of_the_rod():
    tool = synthetic.hammer()
    side = np.cross(np.array([0, 0, 1.0]), tool["handle_axis"])
    p1_side = tool["handle_centre"] - 0.03 * tool["handle_axis"] + tool["radius_m"] * side
    middle_rule = FrameFitParams(lying_hold_toward_centroid=False)
    fitted = local_frame("hold", "rod", tool["points"], tool["points"][tool["part"]], p1_side,
                         params=middle_rule)
    top = tool["handle_centre"][2] + tool["radius_m"]
    assert fitted.p1[2] == pytest.approx(top, abs=0.003)
    along = tool["points"][tool["part"]] @ tool["handle_axis"]   # the handle's middle,
    middle = 0.5 * sum(np.percentile(along, [5, 95]))            # not 3 cm along at p1_side
    assert abs(fitted.p1 @ tool["handle_axis"] - middle) < 0.005
    # a lying handle is taken at the same top; the published radial rule keeps p1
    handle = local_frame("hold", "handle", tool["points"], tool["points"][tool["part"]], p1_side,
                         params=middle_rule)
    np.testing.assert_allclose(handle.p1, fitted.p1, atol=0.003)
    kept = local_frame("hold", "handle", tool["points"], tool["points"][tool["part"]], p1_side,
                       params=FrameFitParams(lying_handle_from_above=False))
    np.testing.assert_array_equal(kept.p1, p1_side)


def test_a_lying_hold_moves_toward_the_heavy_end_and_stays_inside_the_part():
    """The hammer's head pulls the tool's centroid along the handle: p1 moves there; a head
    heavy enough to pull the centroid past the handle's end leaves p1 the end margin inside
    the handle's extent; a rod alone keeps p1 at its middle."""
    tool = synthetic.hammer()
    axis, part = tool["handle_axis"], tool["points"][tool["part"]]
    low, high = np.percentile(part @ axis, [5, 95])
    middle = 0.5 * (low + high)
    centroid = tool["points"].mean(axis=0) @ axis
    assert low + 0.02 < centroid < high - 0.02 and centroid > middle + 0.03
    for tau in ("rod", "handle"):
        fitted = local_frame("hold", tau, tool["points"], part, tool["p1"])
        assert fitted.p1 @ axis == pytest.approx(centroid, abs=0.004)
        assert fitted.p1[2] == pytest.approx(tool["handle_centre"][2] + tool["radius_m"], abs=0.003)
    heavy = np.vstack([tool["points"]] + [tool["points"][~tool["part"]]] * 6)
    assert heavy.mean(axis=0) @ axis > high - 0.02
    clamped = local_frame("hold", "rod", heavy, part, tool["p1"])
    assert clamped.p1 @ axis == pytest.approx(high - 0.02, abs=0.004)
    deeper = local_frame("hold", "rod", heavy, part, tool["p1"],
                         params=FrameFitParams(lying_hold_end_margin_m=0.05))
    assert deeper.p1 @ axis == pytest.approx(high - 0.05, abs=0.004)
    rod_alone = local_frame("hold", "rod", part, part, tool["p1"])
    assert rod_alone.p1 @ axis == pytest.approx(middle, abs=0.004)


def test_hold_standing_grip_is_taken_from_behind_the_tools_bulk():
    """An upright pistol tool (grip below a body that reaches 6 cm forward along +x): the hold
    moves p1 from the grip's side round to its back, so z is the forward axis (palm behind the
    grip); with the rule off, z is radial at the queried side point. A grip without bulk
    beside it keeps its side."""
    from dataclasses import replace

    from stages.geometry.local_frame import FrameFitParams

    rng = np.random.default_rng(4)
    grip = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.06], [0, 0, 1], 0.018, 0.10)
    body = synthetic.box_surface(rng, [0.06, 0.0, 0.135], np.eye(3), [0.16, 0.05, 0.05])
    p1 = np.array([0.0, 0.018, 0.06])                          # the grip's +y side
    points = np.vstack([grip, body])
    behind = local_frame("hold", "handle", points, grip, p1)
    assert _deg(behind.world_from_local[:, 2], [1.0, 0, 0]) < 10
    assert behind.p1[0] < -0.015 and abs(behind.p1[2] - 0.06) < 0.021
    side = local_frame("hold", "handle", points, grip, p1,
                       params=replace(FrameFitParams(), hold_from_behind=False))
    assert _deg(side.world_from_local[:, 2], [0, -1.0, 0]) < 10
    alone = local_frame("hold", "handle", grip, grip, p1)      # no bulk: its own side
    assert _deg(alone.world_from_local[:, 2], [0, -1.0, 0]) < 10



def test_hold_from_behind_stays_on_the_grips_surface():
    """A grip seen only from the front and sides (no Gaussians on its back), with Gaussians of
    another part leaked into its set right behind it at 1.8 times its radius and one inside the
    solid: p1 moves to the grip's own surface, as far round to the back as it reaches."""
    rng = np.random.default_rng(4)
    grip = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.06], [0, 0, 1], 0.018, 0.10, caps=False)
    grip = grip[np.abs(np.arctan2(grip[:, 1], grip[:, 0])) < np.radians(150)]
    body = synthetic.box_surface(rng, [0.06, 0.0, 0.135], np.eye(3), [0.16, 0.05, 0.05])
    leaked = np.array([[-0.032, 0.0, 0.06], [-0.031, 0.003, 0.062], [-0.004, 0.0, 0.058]])
    part = np.vstack([grip, leaked])
    fitted = local_frame("hold", "handle", np.vstack([part, body]), part,
                         np.array([0.0, 0.018, 0.06]))
    assert abs(np.hypot(fitted.p1[0], fitted.p1[1]) - 0.018) < 0.003
    assert fitted.p1[0] < -0.012                                 # round at the back


def test_standing_grip_axis_follows_the_centres_of_its_slices():
    """A grip raked 17 deg whose part set also holds the top of a foot flaring forward (as the
    default drill's field does): one line through all the points leans with the foot (~25 deg
    off); the hold's y, fitted through the centres of slices across the grip, leans less
    (~16 deg). A lying grip keeps its line fit."""
    from stages.geometry.local_frame import FrameFitParams, _handle_fit

    rng = np.random.default_rng(0)
    axis = np.array([np.sin(np.radians(17)), 0.0, np.cos(np.radians(17))])
    grip = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.065], axis, 0.018, 0.10, caps=False)
    foot = synthetic.box_surface(rng, [0.02, 0.0, 0.006], np.eye(3), [0.04, 0.045, 0.012])
    body = synthetic.box_surface(rng, [0.08, 0.0, 0.15], np.eye(3), [0.16, 0.05, 0.05])
    part = np.vstack([grip, foot])
    line = _deg(_handle_fit(part, FrameFitParams(), {})[0], axis)
    fitted = local_frame("hold", "handle", np.vstack([part, body]), part,
                         np.array([0.0, 0.018, 0.065]))
    y = fitted.world_from_local[:, 1]
    y_err = min(_deg(y, axis), _deg(-y, axis))
    assert line > 20 and y_err < line - 6, (line, y_err)
    assert fitted.notes["handle_fit"].endswith("+slices")
    lying = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.02], [1.0, 0, 0], 0.015, 0.12)
    flat = local_frame("hold", "handle", lying, lying, np.array([0.0, 0.0, 0.035]))
    assert "slices" not in flat.notes["handle_fit"]


def _flat_bottle(rng, head_offset_m: float):
    """A standing bottle body of elliptic cross-section (10 x 6.7 cm, major axis along world
    x after a 0.5 rad yaw), 20 cm tall, with a small head on top offset along the major axis."""
    body = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.10], [0, 0, 1], 0.05, 0.20)
    body[:, 1] *= 0.67
    head = synthetic.cylinder_surface(rng, [head_offset_m, 0.0, 0.23], [0, 0, 1], 0.012, 0.06)
    turn = synthetic.yaw(0.5)
    return body @ turn.T, head @ turn.T, turn @ np.array([1.0, 0, 0])


def test_hold_flat_standing_body_from_a_narrow_end_at_mid_height():
    """Queried on a broad face near the top, the hold of a standing flat body moves p1 to a
    narrow end at mid-height (z along the section's major axis), on the end away from a head
    that sits off-centre (a sprayer's), on the queried end when the head is centred."""
    rng = np.random.default_rng(2)
    for head_offset, expect_z_sign in [(0.02, 1.0), (-0.02, -1.0), (0.0, -1.0)]:
        body, head, major = _flat_bottle(rng, head_offset)
        minor = np.cross([0, 0, 1.0], major)
        p1 = 0.033 * minor + 0.02 * major + np.array([0, 0, 0.17])    # broad face, high
        fitted = local_frame("hold", "rod", np.vstack([body, head]), body, p1)
        z = fitted.world_from_local[:, 2]
        assert _deg(z, expect_z_sign * major) < 12, (head_offset, z)
        assert abs(fitted.p1[2] - 0.10) < 0.02
        assert abs(fitted.p1 @ major) > 0.04                      # on a narrow end
        assert fitted.notes["behind_rule"] == ("flat_queried" if head_offset == 0 else
                                               "flat_rest")
    # a round body keeps the queried side
    body = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.10], [0, 0, 1], 0.04, 0.20)
    fitted = local_frame("hold", "rod", body, body, np.array([0.0, 0.04, 0.15]))
    assert _deg(fitted.world_from_local[:, 2], [0, -1.0, 0]) < 12


def test_hold_flat_standing_part_faces_a_far_rest_not_the_major_axis():
    """A flat grip whose rest (a barrel) sits 6 cm off its axis, 30 deg from the section's
    major axis: the palm goes straight opposite the rest, as the tool's forward axis is."""
    rng = np.random.default_rng(4)
    grip = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.07], [0, 0, 1], 0.02, 0.12)
    grip[:, 1] *= 0.5                                     # major axis along world x
    towards_rest = synthetic.yaw(np.radians(30.0)) @ np.array([1.0, 0, 0])
    barrel = synthetic.cylinder_surface(rng, [0.0, 0.0, 0.15] + 0.06 * towards_rest,
                                        towards_rest, 0.025, 0.12)
    p1 = np.array([0.0, 0.01, 0.05])
    fitted = local_frame("hold", "handle", np.vstack([grip, barrel]), grip, p1)
    assert fitted.notes["behind_rule"] == "flat_rest"
    z = fitted.world_from_local[:, 2]
    assert _deg(z - (z @ [0, 0, 1.0]) * np.array([0, 0, 1.0]), towards_rest) < 8, z


def test_open_knob_on_a_lying_bottle_with_a_sparse_cap_turns_about_the_bottle_axis():
    # a lying bottle whose cap shows only its upper side as a dozen noisy Gaussians: the
    # cylinder fit and the cap's own PCA are 30 deg off here, the whole tool's long axis is not
    rng = np.random.default_rng(0)
    axis = synthetic.yaw(0.6) @ np.array([1.0, 0, 0])
    centre = np.array([0.1, 0.0, 0.04])
    body = synthetic.cylinder_surface(rng, centre, axis, 0.04, 0.2)
    cap = synthetic.cylinder_surface(rng, centre + 0.11 * axis, axis, 0.016, 0.02,
                                     density_per_m2=2e4, caps=False)
    cap = cap[cap[:, 2] > 0.045][:30]
    cap = cap + rng.normal(0, 4e-3, cap.shape)
    rot = local_frame("open", "knob", np.vstack([body, cap]), cap, cap.mean(axis=0)).world_from_local
    _assert_rotation(rot)
    assert _deg(rot[:, 2], -axis) < 10


def _drill_grip_with_a_foot(seed=5):
    """The synthetic drill's grip as the hold's part, plus the battery's top in front of it
    (a handle cluster that runs into the tool's foot), and a lean of the rest to one side."""
    tool = synthetic.drill(yaw_rad=0.4, seed=seed)
    fwd = tool["forward_axis"]
    side = np.cross(np.array([0, 0, 1.0]), fwd)
    points = tool["points"]
    grip = (np.linalg.norm(points[:, :2], axis=1) < 0.022) & (points[:, 2] > 0.04) \
        & (points[:, 2] < 0.15) & ~tool["part"]
    top = (points[:, 2] > 0.015) & (points[:, 2] < 0.05) & (points @ fwd > 0.0) \
        & (points @ fwd < 0.06) & (np.abs(points @ side) < 0.025) & ~grip
    rng = np.random.default_rng(seed)
    lean = points[(points[:, 2] > 0.15) & (points @ side > 0.0)]
    lean = lean[rng.choice(len(lean), len(lean) // 2, replace=False)]
    return np.vstack([points, lean]), points[grip | top], fwd


def test_hold_standing_grip_axis_ignores_the_foot(monkeypatch):
    import stages.geometry.local_frame as lf

    points, part, fwd = _drill_grip_with_a_foot()
    p1 = np.array([0.0, 0.0, 0.09]) - 0.02 * fwd                 # the back of the grip
    fitted = local_frame("hold", "handle", points, part, p1)
    assert _deg(fitted.world_from_local[:, 1], [0, 0, 1.0]) < 3
    assert _deg(fitted.world_from_local[:, 2], fwd) < 5         # from behind, toward the nose
    monkeypatch.setattr(lf, "GRIP_FOOT_FRACTION", 0.0)
    tilted = local_frame("hold", "handle", points, part, p1)
    assert _deg(tilted.world_from_local[:, 1], [0, 0, 1.0]) > 5


def test_open_of_a_lying_round_cap_keeps_one_tangent_whatever_the_noise():
    """A round knob's tangent is arbitrary, so the frame takes the fixed one the open placement
    was calibrated with (the table's x made orthogonal to the axis), also when the views saw
    only half of the cap. The tool's centroid lies on the knob's axis: orienting y toward it
    flipped the hand with the noise draw."""
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    lay = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])    # axis up -> x
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ lay
    ys = []
    for seed in range(5):
        tool = synthetic.bottle(seed=seed)
        points = (tool["points"] - [0.2, -0.1, 0.0]) @ rot.T + [0.0, 0.0, 0.04]
        p1 = (tool["p1"] - [0.2, -0.1, 0.0]) @ rot.T + [0.0, 0.0, 0.04]
        # the views see the upper half of a lying cap: its section is no longer round
        cap = points[tool["part"]]
        seen = local_frame("open", "knob", points, cap[cap[:, 2] >= 0.04], p1)
        assert seen.notes["in_plane_ratio"] < 0.8, seed
        frame = seen.world_from_local
        _assert_rotation(frame)
        axis = rot @ tool["rotation_axis"]
        assert _deg(frame[:, 2], -axis) < 5, seed
        ys.append(frame[:, 1])
    for seed, y in enumerate(ys):
        assert _deg(y, ys[0]) < 5, seed
    table_x, z = np.array([1.0, 0.0, 0.0]), -(rot @ np.array([0.0, 0.0, 1.0]))
    expected = table_x - (table_x @ z) * z
    assert _deg(ys[0], expected / np.linalg.norm(expected)) < 5
