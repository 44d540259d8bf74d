"""Template clearance: penetration from a tool's points, and the turn that clears p2 and p3."""
import numpy as np

from stages.geometry.clearance import clear_template, enclosed, local_hull_depth, tool_depth
from stages.geometry.keypoints import HandTemplate, template_keypoints


def _cone(n=4000, seed=0):
    """Surface points of a standing truncated cone (radius 4 cm at z = 0 to 2 cm at 0.2 m)."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(0.0, 0.2, n)
    r = 0.04 - 0.1 * z
    a = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(a), r * np.sin(a), z])


def test_depth_inside_and_outside_a_solid():
    pts = _cone()
    assert local_hull_depth(pts, np.array([0.0, 0.0, 0.1])) > 0.025   # on the axis
    assert 0.005 < local_hull_depth(pts, np.array([0.02, 0.0, 0.1])) < 0.015  # r = 3 cm there
    assert local_hull_depth(pts, np.array([0.05, 0.0, 0.1])) == 0.0
    assert local_hull_depth(pts[:10], np.array([0.0, 0.0, 0.1])) == 0.0   # too few points


def test_turn_brings_the_little_finger_point_out_of_a_tapered_part():
    pts = _cone()
    # hold from the side at mid-height: z radial inward, y up the axis; A1 just over 90 deg
    # puts the little finger point below p1 and a little inward, where the cone is wider
    p1 = np.array([-0.03, 0.0, 0.10])
    z, y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    rot = np.column_stack([np.cross(y, z), y, z])
    tmpl = HandTemplate.from_sides(0.08, 0.10, 0.1334)    # A1 ~ 95 deg
    p2, _ = template_keypoints(p1, rot, tmpl)
    assert local_hull_depth(pts, p2) > 0.004
    out = clear_template(p1, rot, tmpl, pts, max_tilt_deg=20)
    assert out["depth_before_m"] > 0.004 and out["depth_m"] <= 0.002
    assert out["tilt_deg"] != 0 and abs(out["tilt_deg"]) <= 20
    assert np.allclose(out["rot"][:, 0], rot[:, 0])      # turned about x: p1 and x stay
    assert np.allclose(out["rot"].T @ out["rot"], np.eye(3), atol=1e-9)
    p2t, p3t = template_keypoints(p1, out["rot"], tmpl)
    assert np.allclose(p2t, out["p2"]) and np.allclose(p3t, out["p3"])
    off = clear_template(p1, rot, tmpl, pts, max_tilt_deg=0)
    assert off["tilt_deg"] == 0 and np.allclose(off["rot"], rot)


def test_a_template_already_outside_is_left_alone():
    pts = _cone()
    p1 = np.array([-0.03, 0.0, 0.10])
    z, y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    rot = np.column_stack([np.cross(y, z), y, z])
    tmpl = HandTemplate.from_sides(0.08, 0.10, 0.0644)    # A1 ~ 40 deg: p2 behind p1
    out = clear_template(p1, rot, tmpl, pts)
    assert out["tilt_deg"] == 0 and out["depth_before_m"] == 0.0
    assert np.allclose(out["rot"], rot)


def test_turn_lifts_the_palm_heel_off_the_table():
    """A hold from behind low on a standing part, approaching 30 deg upward: the palm heel
    p3 = p1 - L13 z would sit under 1 cm above the table top; with a table clearance the
    template turns until both points are 2 cm above it, and without one it turns only out of
    the tool."""
    pts = _cone()
    p1 = np.array([-0.037, 0.0, 0.06])                     # just outside the cone's surface
    z = np.array([np.cos(np.radians(30)), 0.0, np.sin(np.radians(30))])
    y = np.array([-z[2], 0.0, z[0]])
    rot = np.column_stack([np.cross(y, z), y, z])
    tmpl = HandTemplate.from_sides(0.03, 0.107, 0.1)      # A1 ~ 70 deg
    _, p3 = template_keypoints(p1, rot, tmpl)
    assert p3[2] < 0.02
    out = clear_template(p1, rot, tmpl, pts, max_tilt_deg=30, table_clearance_m=0.02)
    assert out["tilt_deg"] != 0 and out["table_short_m"] == 0.0
    assert min(out["p2"][2], out["p3"][2]) >= 0.02
    assert np.allclose(out["rot"][:, 0], rot[:, 0])
    tool_only = clear_template(p1, rot, tmpl, pts, max_tilt_deg=30)   # clears the cone only
    assert abs(tool_only["tilt_deg"]) < abs(out["tilt_deg"]) and tool_only["p3"][2] < 0.02


def test_the_tool_comes_first_when_the_table_cannot_be_cleared():
    """p1 so low that no turn lifts p2 and p3 2 cm off the table: the template still turns
    the little finger point out of the tool, as without a table clearance."""
    pts = _cone()
    p1 = np.array([-0.03, 0.0, 0.10])
    z, y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    rot = np.column_stack([np.cross(y, z), y, z])
    tmpl = HandTemplate.from_sides(0.08, 0.10, 0.1334)    # A1 ~ 95 deg: p2 8 cm below p1
    alone = clear_template(p1, rot, tmpl, pts, max_tilt_deg=20)
    both = clear_template(p1, rot, tmpl, pts, max_tilt_deg=20, table_clearance_m=0.5)
    assert both["tilt_deg"] == alone["tilt_deg"] != 0 and both["depth_m"] <= 0.002
    assert both["table_short_m"] > 0
    # clear of the tool already, but too low for the table: no turn for nothing
    far = clear_template(p1 - np.array([0.03, 0.0, 0.0]), rot, tmpl, pts, max_tilt_deg=20,
                         table_clearance_m=0.5)
    assert far["tilt_deg"] == 0 and far["depth_before_m"] == 0.0


def _box_surface(lo, hi, n, rng):
    """n points on the surface of the box [lo, hi] (m), spread by face area."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    size = hi - lo
    areas = np.array([size[1] * size[2], size[0] * size[2], size[0] * size[1]] * 2)
    face = rng.choice(6, size=n, p=areas / areas.sum())
    pts = lo + rng.uniform(0, 1, (n, 3)) * size
    axis = face % 3
    pts[np.arange(n), axis] = np.where(face < 3, lo[axis], hi[axis])
    return pts


def _sprayer_like(seed=0):
    """A body standing on the table (no bottom face: the views never see it) under a head
    that overhangs its front (+y) by 3 cm, 2 cm above the body's top."""
    rng = np.random.default_rng(seed)
    body = _box_surface([-0.04, -0.04, 0.0], [0.04, 0.04, 0.18], 6000, rng)
    head = _box_surface([-0.02, -0.04, 0.20], [0.02, 0.07, 0.26], 3000, rng)
    return np.vstack([body[body[:, 2] > 0.002], head])


def test_a_crook_the_hull_fills_counts_as_outside():
    pts = _sprayer_like()
    crook = np.array([0.0, 0.055, 0.19])      # under the overhang, in front of the body
    inside = np.array([0.0, 0.0, 0.12])       # in the body
    assert local_hull_depth(pts, crook) > 0.005                  # the hull calls it solid
    assert not enclosed(pts, crook) and enclosed(pts, inside)
    assert tool_depth(pts, crook) == 0.0
    assert tool_depth(pts, inside) == local_hull_depth(pts, inside) > 0.02
    assert tool_depth(pts, crook, enclosure_depth_m=None) == local_hull_depth(pts, crook)
    # the table closes the missing bottom face: a point low in the body is still enclosed
    assert enclosed(pts, np.array([0.0, 0.0, 0.01]))


def test_a_stray_ray_between_gaussians_does_not_open_a_tool():
    """A hole in a body's wall (sparse Gaussians) lets a ray or two out of a point inside it:
    the any-ray rule called that point a concavity (outside), the fraction rule keeps it
    inside; the crook, open over a wide cone, stays outside under both."""
    pts = _sprayer_like()
    inside = np.array([0.0, 0.0, 0.12])
    from stages.geometry.clearance import sphere_directions

    rays = sphere_directions(128)
    ray = rays[np.argmax(rays @ np.array([-1.0, 0.0, 0.0]))]     # one ray out of a side wall
    through = (pts - inside) @ ray
    across = np.linalg.norm(pts - inside - np.outer(through, ray), axis=1)
    holed = pts[(through < 0) | (across > 0.012)]                 # a hole 12 mm round in it
    assert not enclosed(holed, inside, tube_m=0.008)                      # any ray: open
    assert enclosed(holed, inside, tube_m=0.008, open_fraction=0.05)      # a stray ray
    crook = np.array([0.0, 0.058, 0.18])       # under the overhang: 17 % of the rays open
    assert not enclosed(pts, crook, tube_m=0.008, open_fraction=0.05)
    assert tool_depth(holed, inside, tube_m=0.008, open_fraction=0.05) > 0.02


def test_a_shallow_concavity_counts_as_outside_with_the_fraction_rule():
    """Just under the head's overhang, where the local hull puts a point only a few mm deep,
    the enclosure test decides too once it tolerates stray rays (frame defaults): the point
    counts as outside. Without the test there (enclosure only beyond 5 mm) it kept its hull
    depth and the template turned away from where the little finger belongs."""
    from stages.frame import FrameParams

    p = FrameParams()
    pts = _sprayer_like()
    shallow = np.array([0.0, 0.056, 0.174])      # 2.9 mm deep in the hull, 20 % of rays open
    hull = local_hull_depth(pts, shallow)
    assert p.template_clearance_m < hull < 0.005
    assert tool_depth(pts, shallow, enclosure_depth_m=0.005, tube_m=p.template_enclosure_tube_m,
                      open_fraction=p.template_enclosure_open_fraction) == hull
    assert tool_depth(pts, shallow, enclosure_depth_m=p.template_enclosure_depth_m,
                      tube_m=p.template_enclosure_tube_m,
                      open_fraction=p.template_enclosure_open_fraction) == 0.0
