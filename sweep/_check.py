"""Checking a store without changing it: what a resume would find damaged.

:func:`check_store` compares the store with its manifest (:mod:`sweep._manifest`):
every metadata document, coordinate chunk and mask chunk, then verifies the data chunks
(:func:`sweep._integrity.verify_store`). It writes nothing; a resume
(:func:`sweep.run_sweep`) repairs what it names.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ._errors import StoreMismatchError
from ._integrity import IntegrityReport, verify_store
from ._manifest import (
    MANIFEST,
    MANIFEST_ATTR,
    Manifest,
    ManifestError,
    chunk_files,
    document_digest,
    file_digest,
    mask_names,
    read_document,
    read_manifest,
)
from ._store import _is_sweep_store

__all__ = ["StoreCheck", "check_store"]


@dataclass(frozen=True)
class StoreCheck:
    """What :func:`check_store` found.

    Attributes
    ----------
    path : pathlib.Path
        The store.
    problems : tuple of str
        One line per damaged document, coordinate, mask or data chunk, or jobs whose
        marks disagree with their data.
    notes : tuple of str
        Lines that are not damage (a store written before manifests existed).
    integrity : IntegrityReport or None
        The data chunks' verification; None if the store did not open.
    """

    path: Path
    problems: tuple[str, ...]
    notes: tuple[str, ...]
    integrity: IntegrityReport | None

    @property
    def ok(self) -> bool:
        """True when nothing is damaged."""
        return not self.problems


def _file_problems(store: Path, recorded: dict[str, str], names) -> list[str]:
    out = []
    for rel, expected in sorted(recorded.items()):
        if not (store / rel).is_file():
            out.append(f"{rel}: missing")
        elif file_digest(store / rel) != expected:
            out.append(f"{rel}: differs from the manifest")
    out += [
        f"{rel}: not in the manifest"
        for name in names
        for rel in chunk_files(store, name)
        if rel not in recorded
    ]
    return out


def _document_problems(store: Path, manifest: Manifest) -> list[str]:
    out = []
    for rel, expected in sorted(manifest.documents.items()):
        doc = read_document(store / rel)
        if doc is None:
            out.append(f"{rel}: {'unreadable' if (store / rel).exists() else 'missing'}")
        elif document_digest(doc) != expected:
            out.append(f"{rel}: differs from the manifest")
    return out


def _legacy_problems(store: Path, notes: list[str]) -> list[str]:
    """A store without a manifest: its documents against the consolidated copies."""
    root = read_document(store / "zarr.json") or {}
    if (root.get("attributes") or {}).get(MANIFEST_ATTR[0]):
        return [f"{MANIFEST}: missing"]
    notes.append(
        "no manifest (a store written before manifests): documents checked against "
        "their consolidated copies only; a resume writes one"
    )
    copies = ((root.get("consolidated_metadata") or {}).get("metadata")) or {}
    out = []
    for name, copy in sorted(copies.items()):
        if not isinstance(copy, dict) or copy.get("node_type") != "array":
            continue
        doc = read_document(store / name / "zarr.json")
        if doc is None:
            out.append(f"{name}/zarr.json: missing or unreadable")
        elif doc != copy:
            out.append(f"{name}/zarr.json: differs from its consolidated copy")
    return out


def check_store(store: str | os.PathLike[str]) -> StoreCheck:
    """Check a store against its manifest and verify its data chunks; write nothing.

    Parameters
    ----------
    store : path
        A store written by :func:`sweep.run_sweep`.

    Returns
    -------
    StoreCheck
        ``problems``: one line per damaged part (``"<path in the store>: <what>"``).

    Raises
    ------
    StoreMismatchError
        If ``store`` is not a sweep store.
    """
    path = Path(os.fspath(store))
    if not path.is_dir() or not _is_sweep_store(path):
        raise StoreMismatchError(f"{store}: not a sweep store")
    problems: list[str] = []
    notes: list[str] = []
    derive = False
    try:
        manifest = read_manifest(path)
    except ManifestError as exc:
        manifest, derive = None, True
        problems.append(str(exc))
    if manifest is not None:
        problems += _document_problems(path, manifest)
        problems += _file_problems(path, manifest.coordinate_chunks, manifest.coordinates)
        masks = _file_problems(path, manifest.masks, mask_names())
        problems += masks
        derive = bool(masks)
    elif not problems:
        problems += _legacy_problems(path, notes)
    try:
        report = verify_store(path, derive=derive, log=False)
    except Exception as exc:  # the store does not open: its damage is named above
        problems.append(f"data chunks not verified: the store does not open ({exc})")
        report = None
    if report is not None:
        problems += list(report.bad_chunks)
        if report.unwritten:
            problems.append(f"{report.unwritten} jobs marked done have no data")
        if report.corrected and not derive:
            problems.append(
                f"{report.corrected} jobs have done/failed marks that disagree with their data"
            )
    return StoreCheck(path=path, problems=tuple(problems), notes=tuple(notes), integrity=report)
