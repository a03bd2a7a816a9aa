"""params_check and the params layout of shaped worlds (issue #11, SHAPES.md sections 2, 3):
the per-group arrays hold the canonical numbers, and a broken shape parameter gives its
documented code; the struct of circle worlds is unchanged."""

from __future__ import annotations

import ctypes
import math
import re

import pytest
from shape_worlds import mixed_box_world

from nfgen.derive import nf
from nfgen.derive.codegen import layout
from nfgen.runtime.bindings import NfLibrary, generated_sources
from nfgen.world import default_world

WORLD = mixed_box_world()


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request: pytest.FixtureRequest) -> NfLibrary:
    return NfLibrary(WORLD, request.param)


def _check(lib: NfLibrary, p: ctypes.Structure) -> int:
    fn = getattr(lib.lib, lib.names.prefix + "params_check")
    fn.argtypes = [ctypes.POINTER(lib.Params)]
    fn.restype = ctypes.c_int
    return fn(ctypes.byref(p))


def _code(lib: NfLibrary, name: str) -> int:
    header = generated_sources(lib.world, lib.precision)[lib.names.stem + ".h"]
    return int(re.search(rf"#define {lib.names.macro}{name} (\d+)", header).group(1))


def test_circle_world_layout_is_unchanged() -> None:
    assert layout.param_fields(default_world()) == layout.PARAM_FIELDS


def test_groups_hold_the_canonical_numbers(lib: NfLibrary) -> None:
    p = lib.params()
    box = WORLD.obstacles[2]  # Box(p = 2), the only one of its group
    got = list(p.box2[0])
    want = [*box.center, *box.rotation, *box.axes]
    assert got == pytest.approx(want, rel=1e-7)
    assert list(p.workspace_box) == pytest.approx([*WORLD.workspace.rotation, 3.0, 2.5], rel=1e-7)
    assert p.workspace[2] == pytest.approx(math.hypot(3.0, 2.5), rel=1e-7)
    # a polynomial: its centre, then its coefficients about it (Polynomial.centred)
    poly = WORLD.obstacles[4]
    row = list(p.polynomial4[0])
    assert row[:2] == [*poly.center] and len(row) == 2 + 15
    centred = {(i, j): c for i, j, c in poly.centred}
    assert row[2:] == pytest.approx([centred.get(m, 0.0) for m in nf.monomials(4)], rel=1e-7)
    assert _check(lib, p) == 0


CASES = [
    ("half-axis zero", lambda p: p.ellipse[0].__setitem__(4, 0.0), "ERR_PARAM_OBSTACLE"),
    ("half-axis huge", lambda p: p.box4[0].__setitem__(5, 1e9), "ERR_PARAM_OBSTACLE"),
    ("rotation not unit", lambda p: p.box2[0].__setitem__(2, 0.9), "ERR_PARAM_OBSTACLE"),
    ("centre beyond", lambda p: p.box2[0].__setitem__(0, 1e9), "ERR_PARAM_OBSTACLE"),
    ("NaN coefficient", lambda p: p.polynomial4[1].__setitem__(3, math.nan), "ERR_PARAM_NONFINITE"),
    ("polynomial centre", lambda p: p.polynomial4[0].__setitem__(1, -1e9), "ERR_PARAM_OBSTACLE"),
    ("NaN rotation", lambda p: p.ellipse[0].__setitem__(3, math.nan), "ERR_PARAM_NONFINITE"),
    ("workspace a zero", lambda p: p.workspace_box.__setitem__(2, 0.0), "ERR_PARAM_WORKSPACE"),
    ("workspace angle", lambda p: p.workspace_box.__setitem__(0, 2.0), "ERR_PARAM_WORKSPACE"),
]


@pytest.mark.parametrize(("what", "change", "code"), CASES, ids=[c[0] for c in CASES])
def test_a_broken_shape_parameter_gives_its_code(lib, what, change, code) -> None:
    p = lib.params()
    change(p)
    assert _check(lib, p) == _code(lib, code), what


@pytest.mark.parametrize("target", ["ellipse", "box2", "box4", "polynomial4", "workspace"])
def test_goal_inside_a_shape_or_outside_the_box_room_is_refused(lib, target) -> None:
    """params_check: the goal in the free space of every shape (ERR_PARAM_GOAL), which the
    evaluation at the goal relies on; a goal inside a shape is moved there."""
    p = lib.params()
    if target == "workspace":
        p.goal[0], p.goal[1] = 0.1 + 2.99, 2.4  # inside the circumcircle, outside the box
    elif target == "polynomial4":
        p.goal[0], p.goal[1] = -1.5, 1.0  # the centre of the first polynomial
    else:
        row = getattr(p, target)[0]
        p.goal[0], p.goal[1] = row[0], row[1]
    assert _check(lib, p) == _code(lib, "ERR_PARAM_GOAL")


def _move(row, x: float, y: float) -> None:
    row[0], row[1] = x, y


EDITS = [
    # (what, change, code): every change is one a robot program could make at run time
    ("the ellipse onto the circle", lambda p: _move(p.ellipse[0], 0.0, -1.0), "ERR_PARAM_OVERLAP"),
    ("the circle onto a box", lambda p: _move(p.obstacle[0], -1.2, -1.0), "ERR_PARAM_OVERLAP"),
    ("a box onto a polynomial", lambda p: _move(p.box2[0], -1.5, 1.0), "ERR_PARAM_OVERLAP"),
    ("a box out of the room", lambda p: _move(p.box4[0], 3.6, -0.5), "ERR_PARAM_OUTSIDE"),
    ("a circle out of the room", lambda p: _move(p.obstacle[1], 3.0, 2.5), "ERR_PARAM_OUTSIDE"),
    # the world has polynomials: one may have a second region in a larger room
    ("the room edited", lambda p: p.workspace_box.__setitem__(2, 3.1), "ERR_PARAM_WORKSPACE"),
    ("a polynomial moved", lambda p: _move(p.polynomial4[0], -1.4, 1.0), "ERR_PARAM_OBSTACLE"),
    ("the ellipse to free space", lambda p: _move(p.ellipse[0], 1.9, 1.3), "OK"),
    ("a box to free space", lambda p: _move(p.box4[0], 2.1, -1.4), "OK"),  # near a corner
]


@pytest.mark.parametrize(("what", "change", "code"), EDITS, ids=[c[0] for c in EDITS])
def test_edited_geometry_is_checked(lib, what, change, code) -> None:
    """params_check re-checks edited shapes and any obstacle edited next to one (a new
    user's audit: an ellipse moved onto a circle and a box moved out of the room passed):
    bounding discs inside the room and apart, a sound sufficient test; the defaults stay
    certified by the world validation."""
    p = lib.params()
    change(p)
    assert _check(lib, p) == (0 if code == "OK" else _code(lib, code)), what


@pytest.fixture(scope="module", params=["double", "float"])
def lone(request: pytest.FixtureRequest) -> NfLibrary:
    from shaped_worlds import lone_ellipse_world

    return NfLibrary(lone_ellipse_world(), request.param)


def test_room_edits_without_polynomials_check_every_disc(lone) -> None:
    p = lone.params()
    p.workspace[2] = 1.6  # the ellipse's disc (centre 1, radius 0.74) no longer fits
    assert _check(lone, p) == _code(lone, "ERR_PARAM_OUTSIDE")
    p = lone.params()
    p.workspace[2] = 3.5  # larger: every disc still inside
    assert _check(lone, p) == 0


def test_a_rotation_of_norm_below_one_enlarges_the_disc() -> None:
    """(c, s) may be off the unit circle by rounding (float: |c^2 + s^2 - 1| <= 1e-5); such
    a row scales the shape by 1/|(c, s)|, and its disc must grow with it. Float only: the
    double build allows 1e-12, too little for the effect to show."""
    from shaped_worlds import lone_ellipse_world

    lone = NfLibrary(lone_ellipse_world(), "float")
    k = 1.0 - 4e-6
    p = lone.params()
    row = p.ellipse[0]
    row[2], row[3] = k, 0.0
    r = math.hypot(row[4], row[5])
    row[0] = 3.0 - r - 1.5e-6  # inside with the unit rotation, outside with 1/k
    x, r = float(row[0]), math.hypot(float(row[4]), float(row[5]))
    assert x + r < 3.0 - 5e-7 and x + r / k > 3.0 + 5e-7  # the premise, in float values
    assert _check(lone, p) == _code(lone, "ERR_PARAM_OUTSIDE")
