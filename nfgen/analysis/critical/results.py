"""What the critical-point analysis reports: points, detection regions, counts."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class DetectionRegion:
    """The saddle detection region {||grad V|| < eps_s} of Sec. 5.1 around one saddle."""

    eps_s: float
    #: Linearised region {||H d|| < eps_s}: semi-axes eps_s / |lambda_i| (same order as
    #: the ascending eigenvalues) along the eigenvectors ``axes`` (one per row).
    semi_axes: tuple[float, float, float]
    axes: tuple[tuple[float, float, float], ...]
    #: Measured in the theta = g_theta plane: area [m^2] of the connected component around
    #: the saddle, counted on a lattice, and a bracket for it (cells with all corners in the
    #: region, cells with any corner in it).
    area: float
    area_bounds: tuple[float, float]
    #: Part of ``area`` where H(V) also has a negative eigenvalue (both conditions of
    #: Sec. 5.1, i.e. where the controller switches to eq. (27)).
    area_negative_curvature: float
    #: Axis-aligned bounding box [x_min, x_max, y_min, y_max] and its width and height.
    bbox: tuple[float, float, float, float]
    extent: tuple[float, float]
    #: Area of the linearised ellipse in the plane: pi eps_s^2 / |lambda_1 lambda_2|;
    #: None where it exceeds the free space (the linearisation is meaningless there).
    linearised_area: float | None
    lattice_step: float
    lattice_points: int
    #: False if the region reached the edge of the largest window tried.
    bounded: bool
    #: Other critical points inside the same connected region (then it is no longer a
    #: neighbourhood of one saddle), and whether it touches a free-space boundary.
    shared_with: tuple[tuple[float, float, float], ...] = ()
    reaches_boundary: bool = False
    #: ``area`` over the free space's area, and what to change when it is large or
    #: reaches a boundary (see ``region_advice.region_warning``).
    free_space_fraction: float = 0.0
    #: Where the region is too large: the eps_s measured to shrink it to 1 % of the free
    #: space without reaching a boundary (``region_advice.suggest_eps_s``), or None.
    suggested_eps_s: float | None = None
    warning: str | None = None

    def as_json(self) -> dict:
        return {
            "eps_s": self.eps_s,
            "semi_axes": list(self.semi_axes),
            "axes": [list(a) for a in self.axes],
            "area": self.area,
            "area_bounds": list(self.area_bounds),
            "area_negative_curvature": self.area_negative_curvature,
            "bbox": list(self.bbox),
            "extent": list(self.extent),
            "linearised_area": self.linearised_area,
            "lattice_step": self.lattice_step,
            "lattice_points": self.lattice_points,
            "bounded": self.bounded,
            "shared_with": [list(q) for q in self.shared_with],
            "reaches_boundary": self.reaches_boundary,
            "free_space_fraction": self.free_space_fraction,
            "suggested_eps_s": self.suggested_eps_s,
            "warning": self.warning,
        }


@dataclass
class CriticalPoint:
    """One critical point of V, refined with the 50-digit reference."""

    q: tuple[float, float, float]
    #: 'minimum', 'saddle', 'maximum' from the signs of the 3x3 Hessian's eigenvalues, or
    #: 'degenerate' if one is ~0 relative to the largest.
    kind: str
    V: float
    hessian_eigenvalues: tuple[float, float, float]
    #: Unit eigenvectors, one per row, in the order of ``hessian_eigenvalues``.
    hessian_eigenvectors: tuple[tuple[float, float, float], ...]
    #: Eigenvalues (ascending) of the Hessian's (x, y) block: the Hessian in the plane
    #: theta = g_theta (the 3x3 one is that block plus d2V/dtheta2 > 0 on the diagonal).
    xy_eigenvalues: tuple[float, float]
    #: Number of negative eigenvalues of the 3x3 Hessian.
    morse_index: int
    #: ||grad V|| at ``q`` by the reference.
    grad_norm: float
    #: Half-width of a box around (x, y) proven (Krawczyk) to contain the exact critical
    #: point, and of a box proven to contain no other; None if the test failed.
    error_bound: float | None = None
    uniqueness_radius: float | None = None
    detection_region: DetectionRegion | None = None

    def as_json(self) -> dict:
        out = {
            "q": list(self.q),
            "kind": self.kind,
            "V": self.V,
            "hessian_eigenvalues": list(self.hessian_eigenvalues),
            "hessian_eigenvectors": [list(v) for v in self.hessian_eigenvectors],
            "xy_eigenvalues": list(self.xy_eigenvalues),
            "morse_index": self.morse_index,
            "grad_norm": self.grad_norm,
            "error_bound": self.error_bound,
            "uniqueness_radius": self.uniqueness_radius,
        }
        if self.detection_region is not None:
            out["detection_region"] = self.detection_region.as_json()
        return out


@dataclass
class MorseCount:
    """Poincare-Hopf on the free space of the plane theta = g_theta."""

    minima: int
    saddles: int
    maxima: int
    degenerate: int
    index_sum: int
    euler_characteristic: int

    @property
    def holds(self) -> bool:
        return self.degenerate == 0 and self.index_sum == self.euler_characteristic

    def as_json(self) -> dict:
        return {
            "minima": self.minima,
            "saddles": self.saddles,
            "maxima": self.maxima,
            "degenerate": self.degenerate,
            "index_sum": self.index_sum,
            "euler_characteristic": self.euler_characteristic,
            "formula": "minima - saddles + maxima = 1 - N",
            "holds": self.holds,
        }


@dataclass
class Certification:
    """Counts of the interval-arithmetic quadtree and the Krawczyk tests."""

    boxes_examined: int = 0
    excluded_outside: int = 0
    excluded_interval: int = 0
    certified_unique: int = 0
    unresolved: int = 0
    roots_certified: int = 0
    roots: int = 0
    rounds: int = 0
    max_depth: int = 0
    finest_box: float = 0.0
    unresolved_boxes: list[tuple[float, float, float, float]] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    #: For progress reports: the root box's area.
    root_area: float = 0.0

    @property
    def passed(self) -> bool:
        return not self.failures

    def as_json(self) -> dict:
        return {
            "passed": self.passed,
            "boxes_examined": self.boxes_examined,
            "excluded_outside_free_space": self.excluded_outside,
            "excluded_by_interval_test": self.excluded_interval,
            "certified_in_uniqueness_boxes": self.certified_unique,
            "unresolved": self.unresolved,
            "roots": self.roots,
            "roots_certified_unique": self.roots_certified,
            "rounds": self.rounds,
            "max_depth": self.max_depth,
            "finest_box": self.finest_box,
            "unresolved_boxes": [list(b) for b in self.unresolved_boxes[:20]],
            "failures": list(self.failures),
            "method": "quadtree over the workspace's bounding box: a box is discarded if it "
            "lies outside the free space, inside a Krawczyk uniqueness box of a found root, "
            "or if an outward-rounded interval enclosure of F_x or F_y excludes 0",
        }


@dataclass
class CriticalAnalysis:
    """Everything ``nfgen critical-points`` reports for one world."""

    world: str
    eps_s: float
    points: list[CriticalPoint]
    morse: MorseCount
    certification: Certification
    seconds: dict[str, float]

    @property
    def passed(self) -> bool:
        return self.certification.passed and self.morse.holds

    def as_json(self) -> dict:
        return {
            "world": self.world,
            "eps_s": self.eps_s,
            "critical_points": [p.as_json() for p in self.points],
            "morse_count": self.morse.as_json(),
            "certification": self.certification.as_json(),
            "seconds": self.seconds,
        }
