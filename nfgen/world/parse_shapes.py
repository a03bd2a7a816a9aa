"""The [workspace] and [[obstacle]] tables of each ``shape`` -> model classes (issue #11)."""

from __future__ import annotations

from nfgen.errors import WorldError
from nfgen.world.model import (
    Box,
    BoxWorkspace,
    Ellipse,
    Obstacle,
    Polynomial,
    Shape,
    Workspace,
    WorkspaceShape,
)
from nfgen.world.polynomial import (
    MAX_DEGREE,
    PolynomialError,
    centred_terms,
    polynomial_terms,
)
from nfgen.world.schema import _clip, _positive, _values, shape_of

#: Range of a box exponent p: 2 is the rounded box; above 8 the corners are so sharp that
#: (d/a)^(2p) spans more than the float range across the workspace.
EXPONENT_MIN, EXPONENT_MAX = 2, 8


def _exponent(vals: dict, place: str) -> int:
    p = vals.get("exponent", float(EXPONENT_MIN))
    if not float(p).is_integer() or not EXPONENT_MIN <= p <= EXPONENT_MAX:
        raise WorldError(
            place,
            f"must be an integer from {EXPONENT_MIN} to {EXPONENT_MAX}, got {p!r}",
            "use 2 for a rounded box, larger for sharper corners",
        )
    return int(p)


def _pair(vals: dict, key: str, table: str, source: str, where: str) -> tuple[float, float]:
    """A vec2 of positive lengths (half-axes, half-size)."""
    out = []
    for k, v in enumerate(vals[key]):
        out.append(_positive({f"{key}[{k}]": v}, f"{key}[{k}]", table, source, where))
    return out[0], out[1]


def build_workspace(table: dict, source: str) -> WorkspaceShape:
    shape = shape_of(table, "workspace", source)
    vals = _values(table, "workspace", source, shape=shape)
    if shape == "circle":
        return Workspace(
            center=vals["center"], radius=_positive(vals, "radius", "workspace", source)
        )
    return BoxWorkspace(
        center=vals["center"],
        half_size=_pair(vals, "half_size", "workspace", source, ""),
        exponent=_exponent(vals, f"{source}: [workspace].exponent"),
        angle=vals.get("angle", 0.0),
    )


def build_obstacle(raw: dict, source: str, where: str) -> Shape:
    shape = shape_of(raw, "obstacle", source, where)
    vals = _values(raw, "obstacle", source, where=where, shape=shape)
    place = f"{source}: [[obstacle]] {where}"
    margin = vals.get("margin", 0.0)
    if margin < 0:
        raise WorldError(
            f"{place}: margin",
            f"must be >= 0, got {margin!r}",
            "set margin to the safety zone width in metres, or 0",
        )
    if shape == "circle":
        radius = _positive(vals, "radius", "obstacle", source, where=where)
        return Obstacle(center=vals["center"], radius=radius, margin=margin)
    if shape == "polynomial":
        text = vals["beta"]
        try:
            terms = polynomial_terms(text)
            centred_terms(terms, vals["center"])  # what generated code holds: finite
        except PolynomialError as exc:
            raise WorldError(
                f"{place}: beta",
                f"{exc.problem} at character {exc.position} of {_clip(repr(text), 30)}",
                "use numbers, x, y, + - *, / by a number, ** by an integer and parentheses "
                f"(degree <= {MAX_DEGREE})",
            ) from None
        return Polynomial(center=vals["center"], beta=text, terms=terms)
    half = _pair(vals, "half_axes", "obstacle", source, where)
    angle = vals.get("angle", 0.0)
    if shape == "ellipse":
        return Ellipse(center=vals["center"], half_axes=half, angle=angle, margin=margin)
    return Box(
        center=vals["center"],
        half_axes=half,
        angle=angle,
        exponent=_exponent(vals, f"{place}: exponent"),
        margin=margin,
    )
