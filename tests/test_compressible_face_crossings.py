"""A bypass PIG in steady travel on a gas line: its speed stays smooth as it crosses the line's cell faces.

The line used to share the PIG's jump linearly between the two faces either side of it. The steady cell masses
then have a kink at each face, so the face flows that carry them along with the PIG must step by
``A v (rho_up - rho_down)`` as it crosses one; they cannot, and the gas velocity the line reported at the PIG
stepped by about 1 % there, the PIG's speed by up to 3 % (``bench/face_blips.py`` on ``gas_surge``). The jump is
now a ramp one cell wide (``CompressibleLine.pig_shares``) and the velocity is read with the same shares.
"""

import numpy as np
import pytest
from gas_figures import FACE_SETTLED, face_crossing_excursion, face_crossing_travel

from pig_model.barotropic import get_gas
from pig_model.compressible import CompressibleLine, Inlet, Outlet
from pig_model.profile import PipelineProfile
from pig_model.schedule import Schedule

CROSSINGS = 6
"""Least number [1] of faces the PIG must cross in steady travel for the test to see the crossings."""
EXCURSION_TOL = 0.003
"""Bound on the largest deviation of the PIG's speed from its linear trend in steady travel, over its mean
speed: a tenth of the 3 % blips of ``gas_surge`` with the linear share (1.6 % on this line), ten times what is
left with the ramp (0.0091 %; ``python bench/gas_checks.py face_crossings`` prints it, and 1.64 % run on the code
before the ramp, 0ed22ae^)."""


def test_the_speed_in_steady_travel_is_smooth_across_cell_faces():
    time, speed, faces = face_crossing_travel()
    assert np.ptp(faces[time >= FACE_SETTLED]) >= CROSSINGS and speed.min() > 0.0  # travelling, over faces
    assert face_crossing_excursion(time, speed) < EXCURSION_TOL


def test_the_shares_are_the_ramp_s_cell_averages_and_continuous_as_the_nearest_face_changes():
    """The shares sum to one and centre on the PIG; the cells hold the ramp as their averages (the jump's part
    upstream of faces c and c + 1, the sums of the shares before them, are the ramp's averages over cells c - 1
    and c: conservative), and ``fractions`` is the ramp at the faces; shares and fractions, and the shares'
    slope, agree either side of a half-cell point, where the nearest face becomes the next one."""
    y = np.linspace(-1.0, 1.0, 200001)  # cells c - 1 and c, in cells from face c
    for r in np.linspace(-0.5, 0.5, 11):
        shares, fractions = CompressibleLine.pig_shares(r)
        assert shares.sum() == pytest.approx(1.0, abs=1e-15) and shares @ (-1.0, 0.0, 1.0) == pytest.approx(r)
        ramp = np.clip(y - r + 0.5, 0.0, 1.0)  # the jump's part upstream of y, the PIG at r
        before, own = y <= 0.0, y >= 0.0
        assert np.cumsum(shares)[:2] == pytest.approx([np.trapezoid(ramp[before], y[before]),
                                                       np.trapezoid(ramp[own], y[own])], abs=1e-9)
        assert fractions == pytest.approx(np.interp((-1.0, 0.0, 1.0), y, ramp), abs=1e-12)
    (s0, f0), (s1, f1) = CompressibleLine.pig_shares(0.5), CompressibleLine.pig_shares(-0.5)  # face c + 1's
    assert np.array_equal(s0[1:], s1[:2]) and s0[0] == 0.0 == s1[2]  # faces c, c + 1; the face left, the one met
    assert np.array_equal(f0[1:], f1[:2])
    h = 1e-6
    slope = [(CompressibleLine.pig_shares(r + h)[0] - CompressibleLine.pig_shares(r - h)[0]) / (2 * h)
             for r in (0.5, -0.5)]
    assert slope[0][1:] == pytest.approx(slope[1][:2], abs=1e-9)
    assert slope[0][0] == pytest.approx(0.0, abs=1e-9) and slope[1][2] == pytest.approx(0.0, abs=1e-9)


def test_the_whole_jump_acts_on_interior_faces_and_moves_continuously_to_the_ends():
    """From the inlet to the outlet, the PIG's jump adds up to one on faces 1 to N - 1 (an inlet's flow may be
    imposed; a share on face 0 would be lost), and no face's share changes by more than the PIG's travel in
    cells times the shares' steepest slope, 1 (its held ends and the ends' folded shares included)."""
    line = CompressibleLine(PipelineProfile((0.0, 1000.0), (0.0, 0.0), (0.3, 0.3)), get_gas("natural_gas"),
                            Inlet("mass_flow", Schedule.constant("inlet_mass_flow", "kg/s", 1.0)),
                            Outlet("pressure", 20e5), cells=8)
    x = np.linspace(0.0, 1000.0, 8001)
    faces = np.zeros((len(x), line.N + 1))
    for k, xk in enumerate(x):
        c, r = line.pig_faces(xk)
        faces[k, c - 1:c + 2] = line.jump_shares(c, r)[0]
    assert np.allclose(faces.sum(axis=1), 1.0, rtol=0.0, atol=1e-15)
    assert not faces[:, 0].any() and not faces[:, -1].any() and faces[:, 1:-1].min() >= 0.0
    assert np.abs(np.diff(faces, axis=0)).max() <= np.diff(x)[0] / line.dx * (1.0 + 1e-9)
