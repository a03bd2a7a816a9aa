"""The C API's data layout: parameter and output structs, return codes.

One description serves the header template, ``manifest.json`` and the ctypes bindings
of :mod:`nfgen.runtime`, so that the three cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from nfgen.beta_scale import log_beta_scale_of
from nfgen.world import GAIN_NAMES, KAPPA_MIN, World


@dataclass(frozen=True)
class Field:
    name: str
    #: Array shape; () for a scalar. "N" stands for the obstacle capacity.
    shape: tuple[int | str, ...]
    unit: str
    doc: str

    def c_declarator(self, capacity_macro: str) -> str:
        dims = "".join(f"[{capacity_macro if d == 'N' else d}]" for d in self.shape)
        return f"{self.name}{dims}"

    def size(self, capacity: int) -> int:
        n = 1
        for d in self.shape:
            n *= capacity if d == "N" else int(d)
        return n


_GAIN_DOCS = {
    "kappa": ("1", f"NF exponent, eq. (4); >= {KAPPA_MIN:g}"),
    "k_w": ("m^2", "orientation weight of C, eq. (5)"),
    "a": ("1", "gain a of eq. (7)"),
    "b_bar": ("1", "gain b_bar of eq. (8)"),
    "eps_g": ("1", "eps_g of h(g), eq. (10)"),
    "eps_e": ("1", "eps_e of eq. (9)"),
    "eps_f": ("1", "eps_f of eq. (9)"),
}

PARAM_FIELDS: tuple[Field, ...] = (
    Field("goal", (3,), "m, m, rad", "goal pose x, y, theta"),
    Field("workspace", (3,), "m", "workspace centre x, y and radius rho_0, eq. (3)"),
    Field("obstacle", ("N", 3), "m", "per obstacle: centre x, y and radius + margin, eq. (2)"),
    *(Field(g, (), *_GAIN_DOCS[g]) for g in GAIN_NAMES),
    Field("eps_s", (), "1", "saddle detection threshold on ||grad V||, Sec. 5.1"),
    Field("a1", (), "m/s", "largest a1 of the escape control, eq. (27)"),
    Field("a2", (), "rad/s", "a2 of eq. (27)"),
    Field("w", (), "rad/s", "angular frequency w of eq. (27)"),
    Field("b1", (), "m/s", "largest b1 of eq. (27)"),
    Field("wheel_radius", (), "m", "wheel radius r"),
    Field("track", (), "m", "distance between the wheels d"),
    Field("wheel_speed_max", (), "rad/s", "wheel speed limit omega_max, eqs. (28)-(30)"),
    # Last, so that the offsets of the fields above do not change.
    Field("log_beta_scale", (), "1", "ln c: V = C (C^kappa + c beta)^(-1/kappa); 0 = eq. (4)"),
)

OUT_FIELDS: tuple[Field, ...] = (
    Field("V", (), "1", "navigation function V, eq. (4)"),
    Field("grad", (3,), "1/m, 1/m, 1/rad", "gradient of V with respect to x, y, theta"),
    Field("hess", (9,), "-", "Hessian H(V), row-major 3x3, symmetric"),
    Field("grad_norm", (), "-", "||grad V||, the saddle test of Sec. 5.1"),
    Field("u_new", (2,), "m/s, rad/s", "control (v, omega) of the new algorithm, eqs. (7)-(10)"),
    Field("u_ref", (2,), "m/s, rad/s", "control (v, omega) of the reference algorithm, eq. (31)"),
)

#: Return codes of the generated functions (also the controller's first codes).
RETURN_CODES: tuple[tuple[str, int, str], ...] = (
    ("OK", 0, "success; outputs are finite"),
    ("ERR_INPUT", 1, "the pose is not finite (NaN or Inf)"),
    (
        "ERR_PARAMS",
        2,
        f"a parameter is out of range (kappa < {KAPPA_MIN:g}, a gain <= 0, non-finite value)",
    ),
    ("ERR_OUTSIDE", 3, "the pose is outside the workspace or inside an inflated obstacle"),
    ("ERR_NONFINITE", 4, "an intermediate result was not finite (parameters beyond the limits)"),
)


def _shape_key(o) -> str:
    from nfgen.derive.symbols import kind_key

    return kind_key(o)


@dataclass(frozen=True)
class Group:
    """One loop of the generated code over obstacles of one kind (SHAPES.md section 2).

    ``key``: ellipse, box<p> or polynomial<D> (D the world's largest degree, smaller
    polynomials zero-padded); ``indices``: each member's 0-based index in the world file.
    """

    key: str
    indices: tuple[int, ...]

    @property
    def field(self) -> str:
        return self.key

    @property
    def width(self) -> int:
        if self.key.startswith("polynomial"):
            d = int(self.key[len("polynomial") :])
            return 2 + (d + 1) * (d + 2) // 2  # the centre, then the coefficients
        return 6

    @property
    def count(self) -> int:
        return len(self.indices)


def circle_indices(world: World) -> tuple[int, ...]:
    return tuple(i for i, o in enumerate(world.obstacles) if o.kind == "circle")


def groups(world: World) -> tuple[Group, ...]:
    """The shape groups of ``world`` after the circles: ellipses, boxes by p, polynomials."""
    keys: dict[str, list[int]] = {}
    poly = [i for i, o in enumerate(world.obstacles) if o.kind == "polynomial"]
    for i, o in enumerate(world.obstacles):
        if o.kind in ("ellipse", "box"):
            keys.setdefault(_shape_key(o), []).append(i)
    out = [Group("ellipse", tuple(keys.pop("ellipse")))] if "ellipse" in keys else []
    out += [Group(k, tuple(keys[k])) for k in sorted(keys, key=lambda k: int(k[3:]))]
    if poly:
        d = max(world.obstacles[i].degree for i in poly)
        out.append(Group(f"polynomial{d}", tuple(poly)))
    return tuple(out)


def n_circles(world: World) -> int:
    """The circles' count: the length of the ``obstacle`` array (N_OBSTACLES in C)."""
    return len(circle_indices(world))


def param_fields(world: World) -> tuple[Field, ...]:
    """PARAM_FIELDS and, after them (circle worlds keep their layout), the shape groups'
    arrays and the box workspace's rotation and half-sizes."""
    extra = []
    if world.workspace.kind == "box":
        extra.append(
            Field(
                "workspace_box",
                (4,),
                "1, 1, m, m",
                "box workspace: cos, sin of its angle, half-sizes a, b (workspace[2] is "
                "hypot(a, b), the size scale)",
            )
        )
    for g in groups(world):
        if g.key.startswith("polynomial"):
            doc = (
                "per polynomial: centre x, y, then the coefficients c'_ij of d_x^i d_y^j, "
                "d = r - centre, by degree then i descending"
            )
            unit = "m, m, -"
        else:
            doc = f"per {g.key}: centre x, y, cos, sin of the angle, half-axes a, b + margin"
            unit = "m, m, 1, 1, m, m"
        extra.append(Field(g.field, (g.count, g.width), unit, doc))
    return (*PARAM_FIELDS, *extra)


def capacity(n: int) -> int:
    """Array length for n obstacles (C99 forbids zero-length arrays)."""
    return max(n, 1)


def param_values(world: World) -> dict[str, list | float]:
    """The world's numbers by struct field (obstacle as a list of [x, y, rho])."""
    g, s, r = world.gains, world.saddle, world.robot
    circles = [world.obstacles[i] for i in circle_indices(world)]
    values: dict[str, list | float] = {
        "goal": list(world.goal),
        "workspace": [*world.workspace.center, world.workspace.radius],
        "obstacle": [[*o.center, o.rho] for o in circles] or [[0.0, 0.0, 0.0]],
    }
    values |= {name: getattr(g, name) for name in GAIN_NAMES}
    values |= {k: getattr(s, k) for k in ("eps_s", "a1", "a2", "w", "b1")}
    values |= {k: getattr(r, k) for k in ("wheel_radius", "track", "wheel_speed_max")}
    values["log_beta_scale"] = log_beta_scale_of(world)
    if world.workspace.kind == "box":
        values["workspace_box"] = [*world.workspace.rotation, *world.workspace.axes]
    for g in groups(world):
        from nfgen.derive.symbols import runtime_values

        d = int(g.key[len("polynomial") :]) if g.key.startswith("polynomial") else None
        values[g.field] = [list(runtime_values(world.obstacles[i], d)) for i in g.indices]
    return values
