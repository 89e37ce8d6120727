"""Simulations kept on disk between runs (``--simulation-cache DIR``).

A comparison of a real line runs hundreds of simulations; the next comparison of the
same survey and line with another effect added runs the same ones again. A store is a
folder of ``.npz`` files, one per simulated pass, named by the content of the run's
inputs (:func:`cwa.compare.simulations.run_key`) together with :func:`code_fingerprint`:
the bytes of every module of cwa and the versions of the numerical libraries, so that
an outcome computed by other code is never taken. The folder carries a cwa manifest,
as every folder cwa writes into does (:mod:`cwa.outputs`); each file is written aside
and moved into place whole, so an interrupted run leaves only complete outcomes.
Files hold plain arrays (read without pickle).
``cwa compare`` and ``cwa report`` (its model comparison) take the same folder.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from cwa import __version__
from cwa.errors import InputError
from cwa.outputs import MANIFEST_NAME
from cwa.wear.per_pass import PassWear

_NWR = "nwr__"


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of cwa's own modules and the numerical libraries' versions (hex)."""
    import numba
    import scipy

    h = hashlib.sha256()
    h.update(f"{np.__version__} {scipy.__version__} {numba.__version__}".encode())
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*.py")):
        h.update(path.relative_to(package).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


class SimulationStore:
    """A folder of simulated passes, by the digest of their inputs.

    Parameters
    ----------
    folder : path
        Made (with a manifest) when the first outcome is stored; an existing one must be
        cwa's (or empty).
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        base = self.folder
        while not base.exists() and base != base.parent:
            base = base.parent
        if base != self.folder and not base.is_dir():
            raise InputError(f"--simulation-cache {folder}: {base} is not a folder")
        if not os.access(base, os.W_OK):
            raise InputError(f"--simulation-cache {folder}: cannot write in {base}")
        if self.folder.exists():
            if not self.folder.is_dir():
                raise InputError(f"--simulation-cache {folder}: exists and is not a folder")
            owned = (self.folder / MANIFEST_NAME).is_file()
            if not owned and any(self.folder.iterdir()):
                raise InputError(
                    f"--simulation-cache {folder}: folder exists and was not made by cwa (no "
                    f"{MANIFEST_NAME}); choose another folder or remove it"
                )

    def _made(self) -> None:
        # made with the first outcome: a run refused before any simulation leaves nothing
        self.folder.mkdir(parents=True, exist_ok=True)
        manifest = self.folder / MANIFEST_NAME
        if not manifest.is_file():
            created = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
            manifest.write_text(
                json.dumps(
                    {
                        "tool": "cwa",
                        "version": __version__,
                        "command": "--simulation-cache of cwa compare and cwa report",
                        "created_utc": created,
                        "contents": "one simulated pass per .npz, by the digest of its inputs",
                    },
                    indent=2,
                )
                + "\n"
            )

    def _path(self, key: bytes) -> Path:
        digest = hashlib.blake2b(key + code_fingerprint().encode(), digest_size=20)
        return self.folder / f"{digest.hexdigest()}.npz"

    def holds(self, key: bytes) -> bool:
        """Whether an outcome is stored for ``key``."""
        return self._path(key).is_file()

    def get(self, key: bytes):
        """The outcome stored for ``key``, or None (absent or unreadable)."""
        from cwa.compare.simulations import RunOutcome

        path = self._path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
            return None  # a damaged file is a miss; the run replaces it
        try:
            wear = PassWear(
                bin_edges_m=arrays["bin_edges_m"],
                wires_per_contact=int(arrays["wires_per_contact"]),
                sample_count=arrays["sample_count"],
                mean_contact_force_n=arrays["mean_contact_force_n"],
                mean_current_a=arrays["mean_current_a"],
                contact_loss_fraction=arrays["contact_loss_fraction"],
                nwr_mm3_per_km={k[len(_NWR) :]: v for k, v in arrays.items() if k.startswith(_NWR)},
                worn_area_mm2=arrays["worn_area_mm2"],
                arc_current_a=arrays.get("arc_current_a"),
            )
            return RunOutcome(
                wear=wear,
                min_force_n=arrays["min_force_n"],
                force_position_m=arrays["force_position_m"],
                contact_force_n=arrays["contact_force_n"],
            )
        except KeyError:
            return None

    def put(self, key: bytes, outcome) -> None:
        """Store ``outcome`` for ``key``, written aside and moved into place whole."""
        wear = outcome.wear
        arrays = {
            "bin_edges_m": wear.bin_edges_m,
            "wires_per_contact": np.asarray(wear.wires_per_contact),
            "sample_count": wear.sample_count,
            "mean_contact_force_n": wear.mean_contact_force_n,
            "mean_current_a": wear.mean_current_a,
            "contact_loss_fraction": wear.contact_loss_fraction,
            "worn_area_mm2": wear.worn_area_mm2,
            "min_force_n": outcome.min_force_n,
            "force_position_m": outcome.force_position_m,
            "contact_force_n": outcome.contact_force_n,
            **{f"{_NWR}{name}": rate for name, rate in wear.nwr_mm3_per_km.items()},
        }
        if wear.arc_current_a is not None:
            arrays["arc_current_a"] = wear.arc_current_a
        try:
            self._made()
            fd, tmp = tempfile.mkstemp(prefix=".", suffix=".npz", dir=self.folder)
        except OSError as exc:
            raise InputError(f"--simulation-cache {self.folder}: {exc.strerror}") from None
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)
            os.replace(tmp, self._path(key))
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            raise InputError(f"--simulation-cache {self.folder}: {exc.strerror}") from None
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


def open_store(folder: str | Path, out_dir: str | Path, inputs) -> SimulationStore:
    """The store of ``--simulation-cache``, refused inside the output folder or an input."""
    resolved = Path(folder).resolve()
    out = Path(out_dir).resolve()
    if resolved == out or out in resolved.parents:
        raise InputError(
            f"--simulation-cache {folder}: inside --out {out_dir}, which each run replaces; "
            "choose a folder of its own"
        )
    for inp in inputs:
        p = Path(inp).resolve()
        if p == resolved:
            raise InputError(f"--simulation-cache {folder}: is the input {inp}, not a folder")
        if resolved in p.parents:
            raise InputError(f"--simulation-cache {folder}: holds the input {inp}")
    return SimulationStore(folder)
