"""Output folders that cwa owns: built aside, moved into place whole, with a manifest.

A folder cwa writes carries ``cwa-manifest.json`` (what made it, from which input, which
files). cwa refuses to write into an existing folder that has no manifest, so it never
overwrites a user's own files, and it builds the new content in a temporary sibling
folder that replaces the old one only when everything succeeded: a failed run leaves
nothing behind.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from cwa import __version__
from cwa.errors import InputError

MANIFEST_NAME = "cwa-manifest.json"
#: Floats in the result tables cwa writes as CSV (not the raw simulated histories, which
#: keep full precision for their invariants): ten significant digits keep 0.1 mm and 1 mm
#: positions exact on lines up to 1 000 km, and drop the binary tails of arithmetic on
#: rounded values (10.2 − 9.94 written as 0.26, not 0.2599999999999998).
CSV_FLOAT_FORMAT = "%.10g"


def sha256_of(path: str | Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _nested_outputs(folder: Path) -> list[Path]:
    """Sub-folders that are cwa outputs of their own (e.g. ``report-2024`` in an analysis)."""
    return [p for p in folder.iterdir() if p.is_dir() and (p / MANIFEST_NAME).is_file()]


def _owned(folder: Path) -> bool:
    """A folder is cwa's if it has a manifest, or holds nothing but cwa output folders."""
    if (folder / MANIFEST_NAME).is_file():
        return True
    nested = set(_nested_outputs(folder))
    return all(p in nested for p in folder.iterdir())


def check_folder_path(path: Path) -> None:
    """Refuse an output path that runs through a file, where no folder can be made."""
    for parent in Path(path).parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"{path}: {parent} is a file, not a folder; choose another --out")
            return


def check_writable(out_dir: Path, inputs: list[Path] | tuple = ()) -> None:
    """Refuse folders cwa does not own, and outputs that would overwrite an input."""
    out_dir = Path(out_dir)
    check_folder_path(out_dir)
    if out_dir.exists():
        if not out_dir.is_dir():
            raise InputError(f"{out_dir}: exists and is not a folder; choose another --out")
        if not _owned(out_dir):
            raise InputError(
                f"{out_dir}: folder exists and was not made by cwa (no {MANIFEST_NAME}); "
                "choose another --out or remove it"
            )
    resolved = out_dir.resolve()
    for inp in inputs:
        p = Path(inp).resolve()
        if p == resolved or resolved in p.parents:
            raise InputError(
                f"{out_dir}: the output folder holds the input {inp}; choose another --out "
                "(inputs are never overwritten)"
            )


def check_not_an_input(out_file: Path, inputs) -> None:
    """Refuse an output file that is one of the inputs (``None`` entries are skipped), or
    whose path runs through a file."""
    check_folder_path(out_file)
    target = Path(out_file).resolve()
    for inp in inputs:
        if inp is not None and Path(inp).resolve() == target:
            raise InputError(
                f"--out {out_file}: is the input {inp}; choose another --out "
                "(inputs are never overwritten)"
            )


@contextlib.contextmanager
def output_folder(
    out_dir: str | Path,
    command: str,
    inputs: list[Path] | tuple = (),
    parameters: dict | None = None,
):
    """Yield a temporary folder; on success it becomes ``out_dir`` with a manifest.

    Parameters
    ----------
    out_dir : path
        Final folder. If it exists it must carry a cwa manifest; it is replaced.
    command : str
        The command that writes it (recorded in the manifest).
    inputs : list of path
        Input files (their SHA-256 goes into the manifest).
    parameters : dict, optional
        Settings to record.
    """
    out_dir = Path(out_dir)
    check_writable(out_dir, inputs)
    created = [p for p in [out_dir.parent, *out_dir.parent.parents] if not p.exists()]
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    # mkdtemp makes the folder private (0700); outputs are for everyone the umask allows.
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)
    try:
        yield tmp
        manifest = {
            "tool": "cwa",
            "version": __version__,
            "command": command,
            "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "inputs": [{"path": str(p), "sha256": sha256_of(p)} for p in inputs],
            "parameters": parameters or {},
            "files": sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*") if p.is_file()),
        }
        (tmp / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2) + "\n")
        if out_dir.exists():
            # Keep the outputs nested in the old folder that this run did not remake (a
            # yearly report inside an analysis folder survives a new analysis).
            for nested in _nested_outputs(out_dir):
                if not (tmp / nested.name).exists():
                    nested.rename(tmp / nested.name)
            shutil.rmtree(out_dir)
        tmp.rename(out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for p in created:  # nearest first; only folders this call made, and only if empty
            with contextlib.suppress(OSError):
                p.rmdir()
        raise
