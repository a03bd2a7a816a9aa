"""The world model: what a parsed, validated world file holds."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

# Shapes (issue #11). Every obstacle and workspace class has ``kind``; the obstacle
# functions of each kind are documented in docs/world-format.md and derived once, in
# nfgen.derive.nf; nfgen.world.shapes evaluates them numerically for the geometric checks.


@dataclass(frozen=True)
class Workspace:
    """The circular workspace of eq. (3): beta_0 = radius^2 - ||r - center||^2."""

    center: tuple[float, float]
    radius: float
    kind: ClassVar[str] = "circle"


@dataclass(frozen=True)
class BoxWorkspace:
    """A rounded-box room: beta_0 = a b (1 - ((d_x/a)^(2p) + (d_y/b)^(2p))^(1/p)),
    d = R(-angle)(r - center), (a, b) = half_size, p = exponent."""

    center: tuple[float, float]
    half_size: tuple[float, float]
    exponent: int = 2
    angle: float = 0.0
    kind: ClassVar[str] = "box"

    @property
    def axes(self) -> tuple[float, float]:
        return self.half_size

    @property
    def rotation(self) -> tuple[float, float]:
        """(cos, sin) of the angle, as every backend holds them."""
        return math.cos(self.angle), math.sin(self.angle)

    @property
    def radius(self) -> float:
        """Radius of the circle through the box's corners (the world's size scale)."""
        return math.hypot(*self.half_size)


@dataclass(frozen=True)
class Obstacle:
    """A circle, eq. (2): beta_i = ||r - center||^2 - rho^2, rho = radius + margin."""

    center: tuple[float, float]
    radius: float
    margin: float = 0.0
    kind: ClassVar[str] = "circle"

    @property
    def rho(self) -> float:
        """Inflated radius: the obstacle function (2) uses radius + margin."""
        return self.radius + self.margin


@dataclass(frozen=True)
class Ellipse:
    """beta = a b ((d_x/a)^2 + (d_y/b)^2 - 1), (a, b) = half_axes + margin (not an exact
    offset curve), d = R(-angle)(r - center)."""

    center: tuple[float, float]
    half_axes: tuple[float, float]
    angle: float = 0.0
    margin: float = 0.0
    kind: ClassVar[str] = "ellipse"
    exponent: ClassVar[int] = 1  # a box of exponent 1 is this ellipse

    @property
    def axes(self) -> tuple[float, float]:
        return self.half_axes[0] + self.margin, self.half_axes[1] + self.margin

    @property
    def rotation(self) -> tuple[float, float]:
        return math.cos(self.angle), math.sin(self.angle)


@dataclass(frozen=True)
class Box:
    """A rounded box: beta = a b (((d_x/a)^(2p) + (d_y/b)^(2p))^(1/p) - 1), (a, b) =
    half_axes + margin, p = exponent (integer >= 2), d = R(-angle)(r - center)."""

    center: tuple[float, float]
    half_axes: tuple[float, float]
    angle: float = 0.0
    exponent: int = 2
    margin: float = 0.0
    kind: ClassVar[str] = "box"

    @property
    def axes(self) -> tuple[float, float]:
        return self.half_axes[0] + self.margin, self.half_axes[1] + self.margin

    @property
    def rotation(self) -> tuple[float, float]:
        return math.cos(self.angle), math.sin(self.angle)


@dataclass(frozen=True)
class Polynomial:
    """beta = sum c x^i y^j in absolute coordinates, as the world file gives it.

    ``terms`` are (i, j, c) with c the double nearest the exact value of the parsed text;
    ``center`` is a point inside; ``bound`` the radius around ``center`` of a disc that
    certainly holds the region beta <= 0 (set by the validation, nfgen.world.polycheck).
    """

    center: tuple[float, float]
    beta: str
    terms: tuple[tuple[int, int, float], ...]
    bound: float = 0.0
    kind: ClassVar[str] = "polynomial"

    @property
    def degree(self) -> int:
        return max(i + j for i, j, _ in self.terms)

    @cached_property
    def centred(self) -> tuple[tuple[int, int, float], ...]:
        """(i, j, c') of the same polynomial in d = r - center, sum c'_ij d_x^i d_y^j: the
        exact re-expansion of ``terms`` rounded once (nfgen.world.polynomial.centred_terms),
        the coefficients generated code holds (docs/numerics.md)."""
        from nfgen.world.polynomial import centred_terms

        return centred_terms(self.terms, self.center)


#: Every obstacle kind, in the order generated code loops over them.
Shape = Obstacle | Ellipse | Box | Polynomial
WorkspaceShape = Workspace | BoxWorkspace


@dataclass(frozen=True)
class Gains:
    kappa: float
    k_w: float
    a: float
    b_bar: float
    eps_g: float
    eps_e: float
    eps_f: float
    #: c of V = C (C^kappa + c beta)^(-1/kappa), or "auto" (nfgen.beta_scale, issue #16).
    beta_scale: float | str = 1.0


@dataclass(frozen=True)
class Saddle:
    """Saddle detection (Sec. 5.1) and the escape control of eq. (27).

    ``a1`` and ``b1`` are the largest amplitudes the escape may use; the controller
    scales them so that the mean drift [b1, a1 a2 / (2 w)] points along the Hessian's
    negative-curvature eigenvector (docs/saddle.md).
    """

    eps_s: float
    a1: float = 0.25
    a2: float = 2.0
    w: float = 2.0 * math.pi
    b1: float = 0.05


@dataclass(frozen=True)
class Robot:
    wheel_radius: float
    track: float
    wheel_speed_max: float


@dataclass(frozen=True)
class World:
    name: str
    workspace: WorkspaceShape
    goal: tuple[float, float, float]
    obstacles: tuple[Shape, ...]
    gains: Gains
    saddle: Saddle
    robot: Robot
    #: sha256 of the file's bytes (provenance of generated code).
    source_sha256: str = ""
    source: str = "<world>"

    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    @property
    def warnings(self) -> tuple[str, ...]:
        """Where generated code may refuse this world (nfgen.float_domain): not errors."""
        from nfgen.float_domain import domain_warnings

        return domain_warnings(self)
