"""The Select rule and the context-padding arithmetic."""
from __future__ import annotations

import numpy as np
import pytest

from stages.perception.crops import box_area, crop_resize, mask_box, pad_box
from stages.perception.select import Candidate, label_image, select_levels


def _rect(shape, x0, y0, x1, y1):
    m = np.zeros(shape, bool)
    m[y0:y1, x0:x1] = True
    return m


def _cands():
    shape = (100, 100)
    obj = _rect(shape, 10, 10, 60, 50)                # 50 x 40 box, fully filled
    big = _rect(shape, 10, 10, 40, 50)                # 1200 px = 0.6 of the object box
    small = _rect(shape, 50, 20, 58, 30)              # 80 px = 0.04 of the object box
    ob = mask_box(obj)
    return [Candidate(obj, ob, 0, ob), Candidate(big, mask_box(big), 0, ob),
            Candidate(small, mask_box(small), 0, ob)]


def test_ratio_is_mask_area_over_object_box():
    c = _cands()
    assert c[0].ratio == pytest.approx(1.0)
    assert c[1].ratio == pytest.approx(1200 / 2000)
    assert c[2].ratio == pytest.approx(80 / 2000)


@pytest.mark.parametrize("alpha, parts", [(0.03, []), (0.05, [2]), (0.1, [2]), (0.61, [1, 2])])
def test_part_level_iff_ratio_below_alpha(alpha, parts):
    objects, part_idx = select_levels(_cands(), alpha)
    assert part_idx == parts
    assert sorted(objects + part_idx) == [0, 1, 2]


def test_part_cover_adds_object_level_sub_segments_beneath_the_parts():
    c = _cands()
    objects, part_idx = select_levels(c, 0.1, cover=True)
    assert objects == [0, 1]            # the big sub-segment stays object-level as well
    assert part_idx == [2, 1]           # ... and is drawn on the part level; the object is not
    labels = label_image(c, part_idx, (100, 100))
    assert labels[25, 55] == 1          # the small part on top of the big one
    assert labels[30, 20] == 2          # the big sub-segment's pixels are no longer blank
    assert labels[45, 50] == 0          # object pixels outside every sub-segment stay blank


def test_alpha_out_of_range_is_rejected():
    with pytest.raises(ValueError, match="alpha"):
        select_levels(_cands(), 0.0)


def test_label_image_keeps_small_masks_on_top():
    c = _cands()
    labels = label_image(c, [0, 1, 2], (100, 100))
    assert labels[25, 55] == 3          # small mask inside the object stays visible
    assert labels[30, 20] == 2          # big sub-segment over the object
    assert labels[45, 50] == 1
    assert labels[0, 0] == 0


def test_pad_box_grows_by_gamma_around_the_centre():
    # 20 x 40 box, gamma 0.4: +4 px left/right, +8 px top/bottom
    assert pad_box((10, 20, 30, 60), 0.4, 320, 240) == (6, 12, 34, 68)
    assert pad_box((10, 20, 30, 60), 0.0, 320, 240) == (10, 20, 30, 60)
    w0, h0 = 20, 40
    x0, y0, x1, y1 = pad_box((100, 100, 100 + w0, 100 + h0), 0.6, 320, 240)
    assert (x1 - x0, y1 - y0) == (round(1.6 * w0), round(1.6 * h0))


def test_pad_box_rounds_outward_and_clips_to_the_image():
    assert pad_box((0, 0, 10, 10), 0.5, 320, 240) == (0, 0, 13, 13)
    assert pad_box((315, 235, 320, 240), 1.0, 320, 240) == (312, 232, 320, 240)
    assert pad_box((11, 11, 14, 14), 0.5, 320, 240) == (10, 10, 15, 15)   # 0.75 px -> 1


def test_crop_resize_keeps_the_mask_share():
    rgb = np.zeros((60, 80, 3), np.uint8)
    mask = _rect((60, 80), 20, 10, 40, 30)
    box = pad_box(mask_box(mask), 0.4, 80, 60)
    img, m = crop_resize(rgb, mask, box, 64)
    assert img.shape == (3, 64, 64) and m.shape == (64, 64)
    share = mask.sum() / box_area(box)
    assert float(m.mean()) == pytest.approx(share, abs=0.02)
    assert share == pytest.approx(1 / 1.4 ** 2, abs=0.01)


def test_object_level_keeps_whole_objects_on_top():
    c = _cands()
    labels = label_image(c, [0, 1], (100, 100), whole_on_top=True)
    assert labels[30, 20] == 1          # the big sub-segment does not hide its object
