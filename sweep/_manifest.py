"""The manifest of a store: checksums of everything a resume trusts besides the data chunks.

Data chunks carry their own checksum (zstd frames, :data:`sweep._layout.CHUNK_COMPRESSORS`).
What they do not cover, the manifest ``_sweep/manifest.json`` does:

- every metadata document (the root ``zarr.json`` with its consolidated copy of the
  others, each array's ``zarr.json``, ``_sweep/zarr.json``): the SHA-256 of its parsed
  JSON in canonical form (so that only a change of content counts);
- every chunk file of the coordinates and of the ``done``/``failed`` masks: the SHA-256
  of its bytes;
- a copy of the root attributes (the sweep's identity and configuration) and the chunk
  shape along the space, from which the metadata can be rebuilt;
- a digest of all of the above, so that a damaged manifest is known as such.

The manifest is written when a store is created and rewritten after each write that
changes what it covers (the masks after each flush, the documents after each run record),
always last: a writer killed in between leaves a mismatch, which a resume repairs.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import uuid
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

__all__ = [
    "MANIFEST",
    "MANIFEST_ATTR",
    "Manifest",
    "ManifestError",
    "document_digest",
    "file_digest",
    "mask_digests",
    "mask_names",
    "chunk_files",
    "read_document",
    "read_manifest",
    "refresh_documents",
    "refresh_masks",
    "snapshot",
    "write_manifest",
]

logger = logging.getLogger(__name__)

#: Path of the manifest inside a store.
MANIFEST = "_sweep/manifest.json"
#: Root attribute of stores that keep a manifest (older stores have none).
MANIFEST_ATTR = ("sweep_manifest", MANIFEST)
_FORMAT = "sweep-manifest/1"
_MASKS = ("done", "failed")
_ROOT, _LOG = "zarr.json", "_sweep/zarr.json"


class ManifestError(ValueError):
    """The manifest cannot be read, or its digest does not match its content."""


def file_digest(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _canonical(value: Any) -> bytes:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def read_document(path: Path) -> dict[str, Any] | None:
    """A metadata document (JSON object), or None if missing, unreadable or not an object."""
    try:
        value = json.loads(Path(path).read_bytes())
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def document_digest(doc: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of a parsed metadata document in canonical JSON form."""
    return hashlib.sha256(_canonical(doc)).hexdigest()


@dataclass(frozen=True)
class Manifest:
    """What a store's manifest records.

    Attributes
    ----------
    chunks : tuple of int
        Chunk shape of the store along the space dimensions (jobs).
    arrays, coordinates : tuple of str
        Names of every array of the store, and of those that are coordinates.
    documents : dict of str to str
        ``{store-relative path of a zarr.json: document_digest}``.
    coordinate_chunks, masks : dict of str to str
        ``{store-relative path of a chunk file: file_digest}`` of the coordinates' and
        of the masks' chunk files.
    attributes : dict
        The root attributes.
    """

    chunks: tuple[int, ...]
    arrays: tuple[str, ...]
    coordinates: tuple[str, ...]
    documents: dict[str, str] = field(default_factory=dict)
    coordinate_chunks: dict[str, str] = field(default_factory=dict)
    masks: dict[str, str] = field(default_factory=dict)
    attributes: dict[str, Any] = field(default_factory=dict)

    def _body(self) -> dict[str, Any]:
        return {
            "format": _FORMAT,
            "chunks": list(self.chunks),
            "arrays": list(self.arrays),
            "coordinates": list(self.coordinates),
            "documents": self.documents,
            "coordinate_chunks": self.coordinate_chunks,
            "masks": self.masks,
            "attributes": self.attributes,
        }

    def to_json(self) -> str:
        body = self._body()
        body["digest"] = hashlib.sha256(_canonical(body)).hexdigest()
        return json.dumps(body, indent=1, sort_keys=True)


def read_manifest(store: Path) -> Manifest | None:
    """The store's manifest; None if there is none.

    Raises
    ------
    ManifestError
        If it exists but cannot be read or fails its digest.
    """
    path = Path(store) / MANIFEST
    if not path.exists():
        return None
    try:
        body = json.loads(path.read_bytes())
        stated = body.pop("digest")
        if stated != hashlib.sha256(_canonical(body)).hexdigest():
            raise ManifestError(f"{MANIFEST}: its digest does not match its content")
        if body.get("format") != _FORMAT:
            raise ManifestError(f"{MANIFEST}: unknown format {body.get('format')!r}")
        return Manifest(
            chunks=tuple(int(c) for c in body["chunks"]),
            arrays=tuple(map(str, body["arrays"])),
            coordinates=tuple(map(str, body["coordinates"])),
            documents=dict(body["documents"]),
            coordinate_chunks=dict(body["coordinate_chunks"]),
            masks=dict(body["masks"]),
            attributes=dict(body["attributes"]),
        )
    except ManifestError:
        raise
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ManifestError(f"{MANIFEST}: unreadable ({type(exc).__name__}: {exc})") from None


def write_manifest(store: Path, manifest: Manifest) -> None:
    """Write the manifest atomically (a temporary file renamed into place)."""
    path = Path(store) / MANIFEST
    path.parent.mkdir(exist_ok=True)
    tmp = path.with_name(f".manifest-{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(manifest.to_json())
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def chunk_files(store: Path, name: str) -> list[str]:
    """Store-relative paths of the chunk (or shard) files of array ``name``, sorted."""
    top = Path(store) / name / "c"
    found = []
    for root, _dirs, files in os.walk(top):
        rel = Path(root).relative_to(store).as_posix()
        found += [f"{rel}/{f}" for f in files if not f.endswith(".partial")]
    return sorted(found)


def _digests(store: Path, names: Iterable[str]) -> dict[str, str]:
    return {rel: file_digest(store / rel) for name in names for rel in chunk_files(store, name)}


def _documents(store: Path, arrays: Iterable[str]) -> dict[str, str]:
    out = {}
    for rel in (_ROOT, _LOG, *(f"{a}/zarr.json" for a in arrays)):
        doc = read_document(store / rel)
        if doc is not None:
            out[rel] = document_digest(doc)
    return out


def snapshot(
    store: Path, *, chunks: tuple[int, ...], arrays: Iterable[str], coordinates: Iterable[str]
) -> Manifest:
    """A manifest of the store as it is on disk now (to write once it is verified)."""
    store = Path(store)
    arrays, coordinates = tuple(sorted(arrays)), tuple(sorted(coordinates))
    root = read_document(store / _ROOT) or {}
    return Manifest(
        chunks=tuple(int(c) for c in chunks),
        arrays=arrays,
        coordinates=coordinates,
        documents=_documents(store, arrays),
        coordinate_chunks=_digests(store, coordinates),
        masks=_digests(store, _MASKS),
        attributes=dict(root.get("attributes", {})),
    )


def _current(store: Path) -> Manifest | None:
    """The manifest to update, or None (none, or damaged: the next resume rebuilds it)."""
    try:
        return read_manifest(store)
    except ManifestError as exc:
        logger.warning("store %s: %s; not updated (a resume rebuilds it)", store, exc)
        return None


def refresh_masks(store: Path) -> None:
    """Record the masks' chunk files as they are now (after a flush wrote them)."""
    current = _current(store)
    if current is not None:
        write_manifest(store, replace(current, masks=_digests(Path(store), _MASKS)))


def refresh_documents(store: Path) -> None:
    """Record the root and ``_sweep`` documents as they are now (after a run record)."""
    current = _current(store)
    if current is None:
        return
    documents = dict(current.documents)
    for rel in (_ROOT, _LOG):
        doc = read_document(Path(store) / rel)
        if doc is not None:
            documents[rel] = document_digest(doc)
    write_manifest(store, replace(current, documents=documents))


def mask_names() -> tuple[str, ...]:
    """The arrays whose chunk files the manifest records as masks."""
    return _MASKS


def mask_digests(store: Path) -> dict[str, str]:
    """``{path: file_digest}`` of the masks' chunk files as they are now."""
    return _digests(Path(store), _MASKS)
