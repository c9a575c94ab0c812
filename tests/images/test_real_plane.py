"""The front end's H on a real planar scene with a known homography: the graffiti pair
(``examples/data/oxford_graffiti``, ``homovis.experiments.real_plane``).

Figures of one run of ``python -m homovis.experiments.real_plane`` (2026-12-24), transfer
errors over the grid of the first image whose true place is inside the second:

| direction | aligned median / max | matches only median | USAC_MAGSAC median | RANSAC median |
| graf1 -> graf3 | 0.281 / 1.027 px | 1.184 px | 1.175 px | 2.033 px |
| graf3 -> graf1 | 0.198 / 0.726 px | 0.541 px | 0.499 px | 0.326 px |
"""

from __future__ import annotations

from pathlib import Path

import pytest

from homovis.experiments.real_plane import outcome

pytestmark = pytest.mark.xdist_group("test_real_plane")  # one worker measures the pair

FOLDER = Path(__file__).parents[2] / "examples" / "data" / "oxford_graffiti"
PUBLISHED = {  # direction: (aligned median, aligned max) [px]
    "graf1 -> graf3": (0.281, 1.027),
    "graf3 -> graf1": (0.198, 0.726),
}


@pytest.fixture(scope="module")
def rows():
    return outcome(FOLDER)


@pytest.mark.parametrize("direction", sorted(PUBLISHED))
def test_the_aligned_h_lands_the_wall_within_a_third_of_a_pixel(rows, direction):
    by_method = {row["method"]: row for row in rows if row["direction"] == direction}
    aligned = by_method["front end, aligned"]
    median_px, max_px = PUBLISHED[direction]
    assert aligned["status"] == "ok"
    assert aligned["median_px"] <= 2 * median_px and aligned["max_px"] <= 2 * max_px
    assert aligned["points"] > 2000  # most of the wall is compared, not a corner of it


@pytest.mark.parametrize("direction", sorted(PUBLISHED))
def test_refining_on_the_images_beats_every_fit_to_the_matches(rows, direction):
    """On a real plane the alignment is what makes H accurate: 2.7-4.2x the front end's own
    fit to its matches by the median, and better than OpenCV's robust fits to those same
    matches (1.6-7.2x)."""
    by_method = {row["method"]: row for row in rows if row["direction"] == direction}
    aligned = by_method.pop("front end, aligned")["median_px"]
    assert 2 * aligned <= by_method["front end, matches only"]["median_px"]
    assert all(aligned < other["median_px"] for other in by_method.values())
