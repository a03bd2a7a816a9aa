"""Generated bundles, as the runtime consumes them: the directory ``nfgen generate`` writes.

The simulator, the ctypes bindings and the analyses that run C compile the sources of a
bundle, never C rendered on their own, so what is simulated is byte for byte what is
deployed. A bundle is checked when loaded: every file ``manifest.json`` lists must be
there with the sha256 it records, the manifest must describe this world (name, source
hash, obstacle count, default parameters) and its parameter layout must be the one the
bindings build. A world without a bundle of its own gets one generated into the cache
(``$NFGEN_CACHE/bundles``) by the same public generator as ``nfgen generate``
(:func:`nfgen.derive.codegen.bundle.generate_files`, C only), written atomically.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from nfgen.cache import cache_dir
from nfgen.derive.codegen import layout, provenance
from nfgen.errors import NfgenError
from nfgen.fsio import replace_directory
from nfgen.world import World

PRECISIONS = ("double", "float")
#: Bumped when what a cached bundle holds changes.
CACHE_FORMAT = 1


class BundleError(NfgenError):
    """A bundle directory that is incomplete, edited, or generated for another world."""


@dataclass(frozen=True)
class Bundle:
    """A checked bundle: its directory, its manifest and its C sources and headers."""

    directory: Path
    manifest: dict
    texts: dict[str, str]

    def c_sources(self, precision: str) -> dict[str, str]:
        """``{file name: text}`` of the source and header of ``precision``."""
        entry = self.manifest["precisions"][precision]
        return {name: self.texts[name] for name in (entry["header"], entry["source"])}


def _expect(ok: bool, place: Path, problem: str, fix: str) -> None:
    if not ok:
        raise BundleError(str(place), problem, fix)


def load_bundle(directory: Path, world: World) -> Bundle:
    """Read and check the bundle in ``directory`` for ``world``.

    Raises
    ------
    BundleError
        A missing or unreadable manifest or file, a file whose sha256 differs from the
        manifest's, a manifest for another world or parameter layout.
    """
    directory = Path(directory)
    regen = f"regenerate it: nfgen generate WORLD --out {directory}"
    try:
        manifest = json.loads((directory / "manifest.json").read_text())
    except (OSError, ValueError) as exc:
        raise BundleError(
            str(directory / "manifest.json"), f"cannot be read as JSON ({exc})", regen
        ) from None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    _expect(isinstance(files, dict) and files, directory, "manifest.json lists no files", regen)
    texts: dict[str, str] = {}
    for name, digest in files.items():
        path = directory / name
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise BundleError(str(path), f"cannot be read ({exc.strerror})", regen) from None
        actual = hashlib.sha256(data).hexdigest()
        _expect(
            actual == digest,
            path,
            f"sha256 {actual[:16]}... differs from manifest.json's {digest[:16]}...: the file "
            "was edited or replaced after it was generated",
            regen,
        )
        if name.endswith((".c", ".h")):
            texts[name] = data.decode()
    mw = manifest.get("world", {})
    same_file = mw.get("sha256") == world.source_sha256
    src = "WORLD" if world.source.endswith("(bundled)") else world.source
    no_casadi = "" if any(str(n).endswith(".casadi") for n in files) else " --no-casadi"
    regenerate = f"nfgen generate {src} --out {directory}{no_casadi}"
    for key, want in (
        ("name", world.name),
        ("sha256", world.source_sha256),
        ("n_obstacles", world.n_obstacles),
    ):
        # The same file under another name: it was generated with --name (the C prefix).
        renamed = key == "name" and same_file and isinstance(mw.get(key), str)
        origin = (
            "generated from this file under another name"
            if renamed
            else "generated from another world or an earlier version of this file"
        )
        _expect(
            mw.get(key) == want,
            directory / "manifest.json",
            f"world.{key} is {mw.get(key)!r}, but the world has {want!r}: the bundle was {origin}",
            f"give --name {mw.get(key)} as when it was generated, or regenerate it: {regenerate}"
            if renamed
            else f"regenerate it from this world: {regenerate}",
        )
    params = manifest.get("params", {})
    _expect(
        params.get("defaults") == json.loads(json.dumps(layout.param_values(world))),
        directory / "manifest.json",
        "params.defaults differ from the world's parameters: the bundle was generated from "
        "another world or an earlier version of this file",
        f"regenerate it from this world: {regenerate}",
    )
    fields = [(f.get("name"), f.get("shape")) for f in params.get("fields", [])]
    _expect(
        fields == [(f.name, list(f.shape)) for f in layout.param_fields(world)],
        directory / "manifest.json",
        "the parameter layout differs from this nfgen's bindings (an older generator)",
        regen,
    )
    for precision in PRECISIONS:
        entry = manifest.get("precisions", {}).get(precision, {})
        for role in ("header", "source"):
            _expect(
                entry.get(role) in texts,
                directory / "manifest.json",
                f"names no {precision} {role} among its files",
                regen,
            )
    return Bundle(directory, manifest, texts)


def cache_key(world: World) -> str:
    """What a generated bundle depends on: the world (all of it) and the generator."""
    key = {
        "format": CACHE_FORMAT,
        "world": repr(world),
        "derivation_sha256": provenance.derivation_sha256(),
        "versions": provenance.versions(),
    }
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:32]


@lru_cache(maxsize=32)
def cached_bundle(world: World) -> Bundle:
    """The bundle of ``world`` in the cache, generated there first if missing or damaged."""
    directory = cache_dir() / "bundles" / f"{world.name}-{cache_key(world)}"
    if (directory / "manifest.json").exists():
        try:
            return load_bundle(directory, world)
        except BundleError:  # a damaged cache entry (the cache is ours): generate it again
            import shutil

            shutil.rmtree(directory, ignore_errors=True)
    from nfgen import blockcache
    from nfgen.derive.codegen.bundle import generate_files

    printed = {p: blockcache.printed_blocks(p) for p in PRECISIONS}
    replace_directory(directory, generate_files(world, with_casadi=False, printed=printed))
    return load_bundle(directory, world)


def bundle_for(world: World, directory: Path | None = None) -> Bundle:
    """The bundle in ``directory`` (checked), or the world's cached bundle."""
    return cached_bundle(world) if directory is None else load_bundle(directory, world)
