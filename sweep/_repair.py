"""Reopening a store for a resume: verify what it trusts, rebuild what is damaged, or refuse.

Before a resume writes anything, every metadata document and every coordinate of the
store is checked against the store's manifest (:mod:`sweep._manifest`) and against the
skeleton the sweep itself derives (space, template, chunks: what :func:`create_store`
would write). A document that is missing, unreadable or differs from its manifest entry
is replaced by the first copy that matches the entry: the consolidated copy in the root
document, else the derived one. A coordinate whose values differ from the derived ones is
replaced whole. The root document is rebuilt from the manifest's copy of the attributes,
and the consolidated metadata from the verified documents, never from whatever documents
survive. Every refusal (another sweep, an edited input file, a store whose identity
cannot be told) comes before the first write, so a refused store is left as it was.

Stores written before manifests existed (no ``sweep_manifest`` attribute) are checked
against their consolidated copy and the derived skeleton, and get a manifest.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
import zarr

from ._errors import InputChangedError, StoreDamagedError
from ._layout import ResultSchema
from ._manifest import (
    MANIFEST,
    MANIFEST_ATTR,
    Manifest,
    ManifestError,
    document_digest,
    file_digest,
    mask_digests,
    read_document,
    read_manifest,
)
from ._space import ParameterSpace
from ._store import INPUTS_ATTR, _skeleton, check_identity, derived_coordinates, quiet_zarr

__all__ = ["Reopened", "input_digests", "reopen_store"]

logger = logging.getLogger(__name__)

_ROOT, _LOG = "zarr.json", "_sweep/zarr.json"


@dataclass(frozen=True)
class Reopened:
    """What :func:`reopen_store` found and did.

    Attributes
    ----------
    masks_trusted : bool
        The ``done``/``failed`` chunk files match the manifest (or the store predates
        manifests): the verification may start from them.
    repairs : tuple of str
        One line per document or coordinate rebuilt.
    chunks : tuple of int
        The store's chunk shape along the space.
    arrays, coordinates : tuple of str
        Every array of the store, and its coordinates.
    """

    masks_trusted: bool
    repairs: tuple[str, ...]
    chunks: tuple[int, ...]
    arrays: tuple[str, ...]
    coordinates: tuple[str, ...]


def input_digests(inputs) -> dict[str, str]:
    """``{path as given: SHA-256 of the file}`` for the input files of a sweep.

    Raises
    ------
    InputChangedError
        If a file cannot be read.
    """
    out = {}
    for item in inputs:
        key = os.fspath(item)
        try:
            out[key] = file_digest(Path(key))
        except OSError as exc:
            raise InputChangedError(key, f"cannot be read ({exc.strerror or exc})") from None
    return out


def _load_manifest(path: Path) -> tuple[Manifest | None, str | None]:
    try:
        return read_manifest(path), None
    except ManifestError as exc:
        return None, str(exc)


def _trusted_root(
    path: Path, manifest: Manifest | None, problem: str | None
) -> tuple[dict[str, Any] | None, dict[str, Any], str | None]:
    """The root document if it can be trusted, the root attributes to trust, and what is
    wrong with the manifest (None: nothing, or a store older than manifests)."""
    root = read_document(path / _ROOT)
    if manifest is not None:
        if root is not None and document_digest(root) == manifest.documents.get(_ROOT):
            return root, dict(root.get("attributes", {})), None
        return None, dict(manifest.attributes), None
    attrs = (root or {}).get("attributes")
    if not isinstance(attrs, dict) or "sweep_fingerprint" not in attrs:
        raise StoreDamagedError(
            f"store {path}: its root metadata (zarr.json) is damaged and it has no "
            f"manifest to rebuild it from ({problem or 'none'}); nothing was changed"
        )
    if attrs.get(MANIFEST_ATTR[0]) and problem is None:
        problem = f"{MANIFEST}: missing"
    return root, attrs, problem


def _recorded_inputs(stored: Mapping[str, Any]) -> dict[str, str]:
    """The input digests a store records (none for a store older than them)."""
    try:
        recorded = json.loads(str(stored.get(INPUTS_ATTR) or "{}"))
    except ValueError:
        return {}
    return {str(k): str(v) for k, v in recorded.items()} if isinstance(recorded, dict) else {}


def _check_inputs(path: Path, stored: Mapping[str, Any], inputs: Mapping[str, str]) -> None:
    recorded = _recorded_inputs(stored)
    for name, now in inputs.items():
        then = recorded.get(name)
        if then is not None and then != now:
            raise InputChangedError(
                name,
                f"was edited since the store {path} was written (sha256 {then[:12]}... "
                f"then, {now[:12]}... now)",
            )


def _chunks(
    manifest: Manifest | None, root: dict[str, Any] | None, path: Path, ndim: int
) -> tuple[int, ...]:
    if manifest is not None and len(manifest.chunks) == ndim:
        return manifest.chunks
    consolidated = _consolidated(root)
    for name in ("done", "failed", "error"):
        for doc in (read_document(path / name / "zarr.json"), consolidated.get(name)):
            chunks = _inner_chunks(doc)
            if chunks is not None and len(chunks) == ndim:
                return chunks
    raise StoreDamagedError(
        f"store {path}: the chunk shape of its masks cannot be told (done/zarr.json, "
        "failed/zarr.json and error/zarr.json are damaged and there is no manifest); "
        "nothing was changed"
    )


def _inner_chunks(doc: Any) -> tuple[int, ...] | None:
    try:
        codecs = doc.get("codecs") or []
        if codecs and codecs[0].get("name") == "sharding_indexed":
            return tuple(int(c) for c in codecs[0]["configuration"]["chunk_shape"])
        return tuple(int(c) for c in doc["chunk_grid"]["configuration"]["chunk_shape"])
    except (AttributeError, KeyError, TypeError, ValueError, IndexError):
        return None


def _consolidated(root: dict[str, Any] | None) -> dict[str, Any]:
    meta = ((root or {}).get("consolidated_metadata") or {}).get("metadata")
    return meta if isinstance(meta, dict) else {}


def _choose(
    stored: dict | None, copy: dict | None, derived: dict | None, expected: str | None
) -> tuple[dict | None, str]:
    """The document to keep and where it comes from (``"store"`` when unchanged)."""
    if expected is not None:
        for doc, source in ((stored, "store"), (copy, "the consolidated copy")):
            if doc is not None and document_digest(doc) == expected:
                return doc, source
        return derived, "the sweep's definition"
    if stored is not None and stored in (copy, derived):
        return stored, "store"
    if copy is not None:
        return copy, "the consolidated copy"
    if stored is not None and derived is None:
        return stored, "store"
    return derived, "the sweep's definition"


def _write_json(target: Path, doc: Mapping[str, Any]) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex[:8]}.tmp")
    tmp.write_text(json.dumps(doc, indent=2, allow_nan=True))
    os.replace(tmp, target)


def _why(stored: dict | None, rel: str, path: Path) -> str:
    if not (path / rel).exists():
        return "missing"
    return "unreadable" if stored is None else "differs from the manifest"


class _Plan:
    """The checks of one reopening, then its repairs (all refusals come before writes)."""

    def __init__(self, path: Path, skeleton: Path, manifest, root, attrs) -> None:
        self.path, self.skeleton, self.manifest, self.root = path, skeleton, manifest, root
        self.attrs = attrs
        self.copies = _consolidated(root)
        self.repairs: list[str] = []

    def _expected(self, rel: str) -> str | None:
        return self.manifest.documents.get(rel) if self.manifest is not None else None

    def documents(self, arrays: tuple[str, ...]) -> None:
        """Replace every damaged array document by a verified copy."""
        for name in arrays:
            rel = f"{name}/zarr.json"
            stored = read_document(self.path / rel)
            derived = read_document(self.skeleton / rel)
            doc, source = _choose(stored, self.copies.get(name), derived, self._expected(rel))
            if source != "store" and doc is not None:
                why = _why(stored, rel, self.path)
                _write_json(self.path / rel, doc)
                self.repairs.append(f"{rel}: {why}; rebuilt from {source}")

    def coordinates(self, coordinates: tuple[str, ...]) -> None:
        """Replace, whole, every coordinate whose values differ from the derived ones."""
        for name in coordinates:
            want = zarr.open_array(str(self.skeleton / name), mode="r")
            try:
                have = zarr.open_array(str(self.path / name), mode="r")
                same = have.shape == want.shape and have.dtype == want.dtype
                same = same and bool(np.array_equal(have[...], want[...]))
            except Exception:  # unreadable, undecodable chunk: damaged
                same = False
            if not same:
                shutil.rmtree(self.path / name / "c", ignore_errors=True)
                if (self.skeleton / name / "c").exists():
                    shutil.copytree(self.skeleton / name / "c", self.path / name / "c")
                shutil.copyfile(self.skeleton / name / "zarr.json", self.path / name / "zarr.json")
                self.repairs.append(f"{name}: coordinate values damaged; rebuilt from the sweep")

    def log(self) -> None:
        """The run records' group document: from the store, its copy, or a new, empty one."""
        stored = read_document(self.path / _LOG)
        copy = self.copies.get("_sweep")
        if isinstance(copy, dict):  # as a member of the root's consolidated metadata
            copy = {k: v for k, v in copy.items() if k != "consolidated_metadata"}
        expected = self._expected(_LOG)

        def good(doc: Any) -> bool:
            group = isinstance(doc, dict) and doc.get("node_type") == "group"
            return group and (expected is None or document_digest(doc) == expected)

        if good(stored):
            return
        doc, source = (copy, "the consolidated copy") if good(copy) else (None, "")
        if doc is None:
            doc = {"attributes": {"runs": []}, "zarr_format": 3, "node_type": "group"}
        why = _why(stored, _LOG, self.path)
        _write_json(self.path / _LOG, doc)
        what = f"rebuilt from {source}" if source else "rebuilt without its run records"
        self.repairs.append(f"{_LOG}: {why}; {what}")

    def root_document(self, attrs: dict[str, Any], members: tuple[str, ...]) -> None:
        """The root document: its attributes, then the consolidated verified documents."""
        stored_attrs = (self.root or {}).get("attributes")
        whole = set(members) <= set(self.copies)
        if self.root is not None and stored_attrs == attrs and whole and not self.repairs:
            return
        if self.root is None:
            stored = read_document(self.path / _ROOT)
            self.repairs.append(f"{_ROOT}: {_why(stored, _ROOT, self.path)}; rebuilt")
        _write_json(
            self.path / _ROOT, {"attributes": attrs, "zarr_format": 3, "node_type": "group"}
        )
        with quiet_zarr():
            zarr.consolidate_metadata(str(self.path))


def reopen_store(
    path: Path,
    space: ParameterSpace,
    schema: ResultSchema,
    template: xr.Dataset,
    *,
    config_fingerprint: str | None,
    inputs: Mapping[str, str],
) -> Reopened:
    """Check a store of this sweep before a resume, and repair its metadata.

    Raises
    ------
    DifferentSweepError
        If the store holds another sweep.
    InputChangedError
        If an input file differs from the one the store was written with.
    StoreDamagedError
        If the store's identity or chunk shape cannot be told from what survives.
    """
    manifest, problem = _load_manifest(path)
    root, attrs, problem = _trusted_root(path, manifest, problem)
    check_identity(path, attrs, space, schema, config_fingerprint)
    _check_inputs(path, attrs, inputs)
    chunks = _chunks(manifest, root, path, len(space.dims))
    if problem is not None:
        logger.warning("store %s: %s; the masks are re-derived from the data", path, problem)
    # every refusal is behind: writes from here on. A store older than input digests
    # records the files as they are now (their earlier contents cannot be known).
    recorded = {**inputs, **_recorded_inputs(attrs)}
    attrs = {
        **attrs,
        MANIFEST_ATTR[0]: MANIFEST_ATTR[1],
        INPUTS_ATTR: json.dumps(recorded, sort_keys=True),
    }
    with tempfile.TemporaryDirectory(prefix=f".{path.name}.derived-", dir=path.parent) as tmp:
        skeleton = Path(tmp) / "store.zarr"
        ds, encoding = _skeleton(space, schema, template, chunks, attrs)
        with quiet_zarr():
            ds.to_zarr(
                skeleton,
                mode="w-",
                compute=False,  # metadata and coordinates: no data chunk
                consolidated=False,
                zarr_format=3,
                encoding=encoding,
            )
        arrays = tuple(sorted(map(str, ds.variables)))
        coordinates = derived_coordinates(ds)
        plan = _Plan(path, skeleton, manifest, root, attrs)
        plan.documents(arrays)
        plan.coordinates(coordinates)
        plan.log()
        plan.root_document(attrs, (*arrays, "_sweep"))
    for line in plan.repairs:
        logger.warning("store %s: %s", path, line)
    trusted = manifest is not None and _masks_match(path, manifest)
    legacy = manifest is None and problem is None
    return Reopened(
        masks_trusted=trusted or legacy,
        repairs=tuple(plan.repairs),
        chunks=chunks,
        arrays=arrays,
        coordinates=coordinates,
    )


def _masks_match(path: Path, manifest: Manifest) -> bool:
    return mask_digests(path) == manifest.masks
