"""The world model: the public input format (TOML), parsed and validated.

A world file describes the workspace (a circle or a rounded box), the goal, the
obstacles (circles, ellipses, rounded boxes, polynomials: issue #11), the controller
gains, the saddle-escape constants and the robot. :func:`parse_world` turns the bytes of
such a file into a :class:`World` or raises :class:`~nfgen.errors.WorldError` naming
the table, key or obstacle at fault and how to fix it. Parsing does no I/O: the CLI
reads the file (see :func:`nfgen.cli`), so that everything here is testable on bytes.

Modules: :mod:`.model` (the dataclasses), :mod:`.constants` (limits), :mod:`.schema`
(tables, keys of each shape, single values), :mod:`.parse` (bytes to World),
:mod:`.parse_shapes` (the shaped tables), :mod:`.polynomial` (the whitelisted parser of
a polynomial's ``beta``), :mod:`.geometry` (geometric validation; circles exactly),
:mod:`.shapecheck`, :mod:`.boxsearch` and :mod:`.enclose` (the certified checks of
shapes by interval branch-and-bound), :mod:`.shapes` (each shape's function, numerically).
"""

from nfgen.world.constants import (
    CLEARANCE_REL,
    GAIN_NAMES,
    KAPPA_MAX,
    KAPPA_MIN,
    MAX_LENGTH,
    MAX_OBSTACLES,
    MAX_POSITIVE,
    MAX_WORLD_BYTES,
    MIN_POSITIVE,
)
from nfgen.world.geometry import (
    clear_of_boundaries,
    clearance_tolerance,
    clearance_violation,
    free_space_violation,
    nearest_boundary,
    start_violation,
)
from nfgen.world.model import (
    Box,
    BoxWorkspace,
    Ellipse,
    Gains,
    Obstacle,
    Polynomial,
    Robot,
    Saddle,
    Shape,
    Workspace,
    WorkspaceShape,
    World,
)
from nfgen.world.parse import (
    check_name,
    default_world,
    default_world_bytes,
    parse_world,
    world_name_from_filename,
)

__all__ = [
    "CLEARANCE_REL",
    "GAIN_NAMES",
    "KAPPA_MAX",
    "KAPPA_MIN",
    "MAX_LENGTH",
    "MAX_OBSTACLES",
    "MAX_POSITIVE",
    "MAX_WORLD_BYTES",
    "MIN_POSITIVE",
    "Box",
    "BoxWorkspace",
    "Ellipse",
    "Gains",
    "Obstacle",
    "Polynomial",
    "Robot",
    "Saddle",
    "Shape",
    "Workspace",
    "WorkspaceShape",
    "World",
    "check_name",
    "clear_of_boundaries",
    "clearance_tolerance",
    "clearance_violation",
    "default_world",
    "default_world_bytes",
    "free_space_violation",
    "nearest_boundary",
    "parse_world",
    "start_violation",
    "world_name_from_filename",
]
