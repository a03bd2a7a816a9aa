"""What generated code came from: tool versions and hashes of the derivation and world."""

from __future__ import annotations

import hashlib
from importlib import metadata, resources

import nfgen


def _package_files(package: str, suffixes: tuple[str, ...]) -> list[tuple[str, bytes]]:
    root = resources.files(package)
    out: list[tuple[str, bytes]] = []

    def walk(node, prefix: str) -> None:
        for child in sorted(node.iterdir(), key=lambda c: c.name):
            rel = f"{prefix}{child.name}"
            if child.is_dir():
                if child.name != "__pycache__":
                    walk(child, rel + "/")
            elif child.name.endswith(suffixes):
                out.append((rel, child.read_bytes()))

    walk(root, "")
    return out


def derivation_sha256() -> str:
    """sha256 over the derivation and emitter code (nfgen.derive: .py and templates)."""
    h = hashlib.sha256()
    for rel, data in _package_files("nfgen.derive", (".py", ".jinja")):
        h.update(rel.encode() + b"\0" + hashlib.sha256(data).digest())
    return h.hexdigest()


def template_sha256(name: str) -> str:
    data = resources.files("nfgen.derive.codegen.c").joinpath("templates", name).read_bytes()
    return hashlib.sha256(data).hexdigest()


def versions() -> dict[str, str]:
    out = {"nfgen": nfgen.__version__}
    for dist in ("sympy", "casadi"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:  # pragma: no cover - both are dependencies
            out[dist] = "not installed"
    return out
