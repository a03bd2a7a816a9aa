"""The shape keys of world files (issue #11 item 1; docs/world-format.md)."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

import pytest

from nfgen.errors import WorldError
from nfgen.world import Box, BoxWorkspace, Ellipse, Obstacle, Polynomial, Workspace, parse_world
from nfgen.world.shapes import obstacle_beta

DATA = Path(__file__).parent / "data"
MIXED = (DATA / "mixed.toml").read_text()
MIXED_BOX = (DATA / "mixed_box.toml").read_text()


def parse(text: str):
    return parse_world(text.encode(), source="w.toml", name="w")


def test_mixed_world_has_one_obstacle_of_each_kind_in_file_order() -> None:
    w = parse(MIXED)
    assert isinstance(w.workspace, Workspace)
    assert [type(o) for o in w.obstacles] == [Obstacle, Ellipse, Box, Polynomial]
    e, b, p = w.obstacles[1:]
    assert e.half_axes == (0.6, 0.3) and e.angle == 0.5 and e.axes == pytest.approx((0.7, 0.4))
    assert b.exponent == 2 and b.angle == -0.3 and b.margin == 0.1
    # (x + 1.5)^2 + 4 (y - 1.5)^2 - 0.25 expanded exactly: 11 + 3x - 12y + x^2 + 4y^2
    assert sorted(p.terms) == sorted(
        [(0, 0, 11.0), (1, 0, 3.0), (0, 1, -12.0), (2, 0, 1.0), (0, 2, 4.0)]
    )
    # the region is the ellipse of half-axes 0.5, 0.25: the bound holds it
    assert p.bound >= 0.5


def test_box_workspace_keys_and_defaults() -> None:
    w = parse(MIXED_BOX)
    assert w.workspace == BoxWorkspace(center=(0.0, 0.0), half_size=(3.0, 2.0), exponent=2)
    text = MIXED_BOX.replace("exponent = 2\nangle = 0.0\n", "", 1)
    assert parse(text).workspace == w.workspace  # exponent 2 and angle 0 are the defaults
    assert [o.kind for o in w.obstacles] == ["circle", "ellipse", "box", "polynomial"]


def test_an_ellipse_with_equal_axes_is_the_circle() -> None:
    # beta = a b ((d_x/a)^2 + (d_y/b)^2 - 1) with a = b = rho is ||r - c||^2 - rho^2 (item 1)
    text = MIXED.replace(
        'shape = "ellipse"\ncenter = [1.5, -1.2]\nhalf_axes = [0.6, 0.3]',
        'shape = "ellipse"\ncenter = [1.5, -1.2]\nhalf_axes = [0.3, 0.3]',
    )
    e = parse(text).obstacles[1]
    for x, y in ((1.9, -1.2), (0.0, 0.0), (1.5, -0.8)):
        want = (x - 1.5) ** 2 + (y + 1.2) ** 2 - 0.4**2
        assert math.isclose(float(obstacle_beta(e, x, y)), want, rel_tol=1e-12, abs_tol=1e-15)


BAD = [
    (
        "unknown shape",
        ('shape = "ellipse"', 'shape = "elipse"'),
        ["[[obstacle]] #2 of 4: shape", "unknown shape 'elipse'", 'did you mean "ellipse"'],
    ),
    ("shape not a string", ('shape = "box"', "shape = 3"), ["#3 of 4: shape", "expected a string"]),
    (
        "key of another shape",
        ("half_axes = [0.6, 0.3]", "radius = 0.6"),
        ["#2 of 4: radius", "no key radius for shape 'ellipse'", "is a key of shape 'circle'"],
    ),
    (
        "a key of two other shapes",
        (
            'shape = "ellipse"\ncenter = [1.5, -1.2]\nhalf_axes = [0.6, 0.3]\nangle = 0.5\n'
            "margin = 0.1",
            'shape = "circle"\ncenter = [1.5, -1.2]\nradius = 0.3\nangle = 0.5\nmargin = 0.1',
        ),
        ["#2 of 4: angle", "is a key of shapes 'ellipse', 'box'"],
    ),
    (
        "misspelt key",
        ("half_axes = [0.6, 0.3]", "half_axis = [0.6, 0.3]"),
        ["#2 of 4: half_axis", "did you mean half_axes?"],
    ),
    (
        "missing half_axes",
        ("half_axes = [0.7, 0.4]\n", ""),
        ["#3 of 4: half_axes", "required key is missing"],
    ),
    (
        "exponent 1",
        ("exponent = 2\nmargin", "exponent = 1\nmargin"),
        ["#3 of 4: exponent", "integer from 2 to 8"],
    ),
    (
        "exponent 9",
        ("exponent = 2\nmargin", "exponent = 9\nmargin"),
        ["#3 of 4: exponent", "integer from 2 to 8"],
    ),
    (
        "exponent 2.5",
        ("exponent = 2\nmargin", "exponent = 2.5\nmargin"),
        ["#3 of 4: exponent", "integer from 2 to 8"],
    ),
    (
        "negative half-axis",
        ("half_axes = [0.6, 0.3]", "half_axes = [0.6, -0.3]"),
        ["#2 of 4: half_axes[1]", "must be > 0"],
    ),
    (
        "negative margin",
        ("angle = 0.5\nmargin = 0.1", "angle = 0.5\nmargin = -0.1"),
        ["#2 of 4: margin", ">= 0"],
    ),
    (
        "beta not a string",
        ('beta = "(x + 1.5)**2 + 4*(y - 1.5)**2 - 0.25"', "beta = 1.0"),
        ["#4 of 4: beta", "expected a string"],
    ),
    (
        "bad beta",
        ('beta = "(x + 1.5)**2', 'beta = "(x + 1.5)^2'),
        ["#4 of 4: beta", "character '^' is not allowed", "at character 10"],
    ),
    (
        "unknown workspace shape",
        ("radius = 5.0", 'shape = "disc"\nradius = 5.0'),
        ["[workspace].shape", "unknown shape 'disc'", '"circle", "box"'],
    ),
    (
        "workspace key of box",
        ("radius = 5.0", 'shape = "box"\nradius = 5.0'),
        ["[workspace].radius", "no key radius for shape 'box'"],
    ),
]


@pytest.mark.parametrize(("label", "edit", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_shape_keys_name_place_and_fix(label: str, edit, words: list[str]) -> None:
    old, new = edit
    assert old in MIXED, label
    with pytest.raises(WorldError) as exc:
        parse(MIXED.replace(old, new, 1))
    msg = exc.value.message
    for w in words:
        assert w in msg, f"{label}: {w!r} not in {msg!r}"
    assert "; fix: " in msg


def test_the_obstacles_half_axes_in_a_box_room_suggests_half_size() -> None:
    with pytest.raises(WorldError) as exc:
        parse(MIXED_BOX.replace("half_size = [3.0, 2.0]", "half_axes = [3.0, 2.0]", 1))
    assert "[workspace].half_axes" in exc.value.message
    assert "did you mean half_size?" in exc.value.message


def _finite_difference(f, x: float, y: float, h: float = 1e-6) -> tuple[float, float]:
    return (
        (float(f(x + h, y)) - float(f(x - h, y))) / (2 * h),
        (float(f(x, y + h)) - float(f(x, y - h))) / (2 * h),
    )


@pytest.mark.parametrize("world_text", [MIXED, MIXED_BOX], ids=["mixed", "mixed_box"])
def test_numeric_gradients_match_finite_differences(world_text: str) -> None:
    from nfgen.world.shapes import obstacle_grad, workspace_beta, workspace_grad

    w = parse(world_text)
    for x, y in ((0.3, 0.7), (-0.9, -0.2), (1.1, 1.3)):
        for o in w.obstacles:
            want = _finite_difference(lambda u, v, o=o: obstacle_beta(o, u, v), x, y)
            got = [float(g) for g in obstacle_grad(o, x, y)]
            assert got == pytest.approx(want, rel=1e-6, abs=1e-6), o.kind
        want = _finite_difference(lambda u, v: workspace_beta(w.workspace, u, v), x, y)
        got = [float(g) for g in workspace_grad(w.workspace, x, y)]
        assert got == pytest.approx(want, rel=1e-6, abs=1e-6)


def test_auto_beta_scale_of_a_round_ellipse_is_the_circles() -> None:
    from dataclasses import replace

    from nfgen.world.beta_auto import auto_log_beta_scale

    w = parse(MIXED)
    circles = replace(w, obstacles=(w.obstacles[0], Obstacle((1.5, -1.2), 0.3, 0.1)))
    round_ = replace(w, obstacles=(w.obstacles[0], Ellipse((1.5, -1.2), (0.3, 0.3), 0.5, 0.1)))
    assert auto_log_beta_scale(round_) == pytest.approx(auto_log_beta_scale(circles), abs=1e-9)
    for text in (MIXED, MIXED_BOX):  # shaped worlds: a finite value, no crash
        assert math.isfinite(auto_log_beta_scale(parse(text)))


def test_synthetic_mixed_world_round_trips_through_the_file_format() -> None:
    from nfgen.synthetic import mixed_world, shapes_world_toml

    w = mixed_world(12, seed=3)
    assert [o.kind for o in w.obstacles[:5]] == ["circle", "ellipse", "box", "box", "polynomial"]
    assert {o.exponent for o in w.obstacles if isinstance(o, Box)} == {2, 3}
    again = parse(shapes_world_toml(list(w.obstacles), workspace=w.workspace))
    assert again.obstacles == w.obstacles
    box_room = parse(
        shapes_world_toml(list(parse(MIXED_BOX).obstacles), workspace=parse(MIXED_BOX).workspace)
    )
    assert box_room.workspace == parse(MIXED_BOX).workspace


def test_bundled_room_world_is_the_issue_item_5_room() -> None:
    from importlib import resources

    data = resources.files("nfgen").joinpath("worlds/room.toml").read_bytes()
    w = parse_world(data, source="room.toml", name="room")
    assert isinstance(w.workspace, BoxWorkspace)
    assert [2 * h for h in w.workspace.half_size] == [6.0, 4.0]  # 6 m x 4 m
    kinds = [o.kind for o in w.obstacles]
    assert sorted(kinds) == ["box", "box", "circle", "circle", "ellipse"]
    boxes = [o for o in w.obstacles if isinstance(o, Box)]
    assert any(o.angle == 0.0 for o in boxes) and any(o.angle != 0.0 for o in boxes)
    assert w.warnings == ()


def test_float_domain_warnings_on_shapes() -> None:
    from nfgen.synthetic import shapes_world_toml

    assert parse(MIXED).warnings == () and parse(MIXED_BOX).warnings == ()

    # The same small ellipse as a polynomial near the origin and 900 m away: in absolute
    # coordinates the terms grow like 900^2 while beta stays ~0.25 near the obstacle (float
    # rounding of the terms, 2^-24 * 3e6 ~ 0.2, would swamp beta), but generated code holds
    # it re-expanded about its centre (Polynomial.centred): the same coefficients as at
    # 1 m, inside the domain of docs/numerics.md, no warning. A polynomial whose terms
    # cancel about its centre is warned about (tests/test_world_polynomial.py).
    from nfgen.float_domain import poly_condition

    def world(cx: float) -> str:
        text = f"(x - {cx!r})**2 + 4*y**2 - 0.25"
        p = Polynomial(center=(cx, 0.0), beta=text, terms=())
        ws = Workspace(center=(cx, 0.0), radius=5.0)
        return shapes_world_toml([p], workspace=ws, goal=(cx + 2.0, 0.0, 0.0))

    near, far = parse(world(1.0)), parse(world(900.0))
    assert near.warnings == () and far.warnings == ()
    assert far.obstacles[0].centred == near.obstacles[0].centred
    assert max(abs(c) for _, _, c in far.obstacles[0].terms) > 8e5  # absolute: 900^2
    assert abs(poly_condition(far.obstacles[0]) - poly_condition(near.obstacles[0])) < 1e-3
    assert poly_condition(far.obstacles[0]) < 2  # its bound is the validation's: ~equal


def test_random_shaped_worlds_parse_or_give_a_world_error() -> None:
    # Any values of the shape keys: a World or a WorldError, never another exception.
    from hypothesis import given, settings
    from hypothesis import strategies as st

    num = st.one_of(
        st.floats(-6, 6, allow_nan=False), st.sampled_from([0.0, 1e-30, 1e30, -1.0, 2.0])
    )
    shape = st.sampled_from(["ellipse", "box", "circle", "polynomial"])

    @settings(max_examples=120, deadline=None)
    @given(shape, num, num, num, num, num, st.integers(0, 10), shape)
    def run(kind, cx, cy, a, b, angle, p, ws_kind) -> None:
        lines = [f'shape = "{kind}"', f"center = [{cx!r}, {cy!r}]"]
        if kind == "circle":
            lines.append(f"radius = {abs(a)!r}")
        elif kind == "polynomial":
            lines.append(f'beta = "(x - {cx!r})**2 + (y - {cy!r})**2*{b!r} - {a!r}"')
        else:
            lines += [f"half_axes = [{a!r}, {b!r}]", f"angle = {angle!r}"]
            lines += [f"exponent = {p}"] if kind == "box" else []
        text = MIXED.replace(
            'shape = "ellipse"\ncenter = [1.5, -1.2]\nhalf_axes = [0.6, 0.3]\nangle = 0.5',
            "\n".join(lines),
        )
        if ws_kind == "box":
            text = text.replace(
                "center = [0.0, 0.0]\nradius = 5.0",
                'shape = "box"\ncenter = [0.0, 0.0]\nhalf_size = [5.0, 4.0]',
            )
        with contextlib.suppress(WorldError):
            parse(text)

    run()


def test_the_documented_shapes_example_is_a_valid_world() -> None:
    """docs/world-format.md's shapes block, pasted with the first block's other tables (a
    new user's audit found its box crossing the room's wall)."""
    import re
    from pathlib import Path

    from nfgen.world import parse_world

    doc = (Path(__file__).parent.parent / "docs" / "world-format.md").read_text()
    first, shapes = re.findall(r"```toml\n(.*?)```", doc, flags=re.S)[:2]
    tables = re.split(r"(?m)^(?=\[)", first)
    rest = [t for t in tables if t.startswith(("[goal]", "[gains]", "[saddle]", "[robot]"))]
    assert len(rest) == 4 and 'shape = "box"' in shapes
    world = parse_world((shapes + "\n" + "".join(rest)).encode(), source="doc.toml", name="doc")
    assert {o.kind for o in world.obstacles} == {"ellipse", "box", "polynomial"}
