"""The coarse mannequin (the video's level of detail): the same parts, places, sizes and colours
with about half the triangles; chosen by the picture size."""

from __future__ import annotations

import numpy as np
import pytest

from vgact.animation import mannequin as mq
from vgact.animation.canvas import rest_arrays


def test_lod_follows_the_picture_size():
    assert mq.lod_for(480, 360) == "coarse" and mq.lod_for(320, 240) == "coarse"
    assert mq.lod_for(1280, 960) == "full" and mq.lod_for(960, 720) == "full"
    assert mq.lod_for(360, 640) == "coarse"  # a portrait video is as small


def test_coarse_parts_keep_place_size_and_colour_with_fewer_triangles():
    for index in (0, 5, 11):
        full, coarse = mq.Mannequin(index), mq.Mannequin(index, "coarse")
        assert set(full.parts) == set(coarse.parts) == set(mq.JOINTS) and coarse.colour == full.colour
        n_full = sum(len(m.faces) for m in full.parts.values())
        n_coarse = sum(len(m.faces) for m in coarse.parts.values())
        assert n_coarse <= 0.55 * n_full, (n_coarse, n_full)
        for j in mq.JOINTS:
            a, b = full.parts[j].bounds, coarse.parts[j].bounds
            size = a[1] - a[0]
            assert np.all(np.abs(a - b) <= 0.12 * size + 0.004), (j, a, b)  # the same box, within a few mm
            assert abs(coarse.parts[j].volume / full.parts[j].volume - 1) < 0.2, j
            assert {tuple(c) for c in full.face_rgb[j]} == {tuple(c) for c in coarse.face_rgb[j]}, j


def test_rest_arrays_of_coarse_mannequins_and_an_unknown_lod():
    verts, index = rest_arrays([mq.Mannequin(i, "coarse") for i in range(3)])
    assert len(index) == 3 * 3 * sum(len(m.faces) for m in mq.Mannequin(0, "coarse").parts.values())
    assert index.max() < len(verts)
    with pytest.raises(ValueError, match="level of detail"):
        mq.Mannequin(0, "tiny")
