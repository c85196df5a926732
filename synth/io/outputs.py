"""Output files and directories: atomic writes, the ``--out`` check, and a manifest of what synth wrote.

**Atomic writes.** :func:`atomic_write` and :func:`atomic_path` write to a temporary file in the
target's directory (``.NAME.XXXXXXXX.tmp.SUFFIX``), flush and fsync it, and rename it over the
target with :func:`os.replace` (atomic on POSIX and Windows within one file system). A reader, an
interruption or a crash sees the previous file or the complete new one, never a half-written file;
a failed write leaves no temporary file behind.

**Output directories.** :class:`OutputDir` checks an ``--out DIR`` before any computation (a
clear :class:`OutputError` naming the option and the path when it is an existing file or cannot be
created or written), then keeps ``DIR/.synth-manifest.json``: per *group* (``"sweep"``,
``"compare"``, ``"simulate STEM"``, ``"task STEM"``) the files the last run of that group wrote.
A new run of a group first removes its previous run's files, only those (a file synth did not
write is never touched), so a re-used directory holds the new run's files only.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path, PurePosixPath

from synth.errors import InputError

#: The manifest's name inside an output directory.
MANIFEST = ".synth-manifest.json"


class OutputError(InputError):
    """An output destination cannot be used: an existing file where a directory is wanted, a
    directory that cannot be created, or a file that cannot be written."""


def _fsync_dir(path: Path) -> None:
    """Make a rename in ``path`` durable (POSIX; a no-op where directories cannot be opened)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _mode_for(target: Path) -> int:
    """The permissions of an existing ``target``, else those a new file gets (``0o666`` less the umask)."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Write ``path`` atomically through a temporary file that the block fills.

    ``with atomic_path(target) as tmp: write(tmp)``: the writer fills a temporary file next to
    ``target`` (same suffix, so that e.g. matplotlib infers the format), which replaces ``target``
    when the block ends without an exception; on an exception it is removed and ``target`` is
    untouched.
    """
    target = Path(path)
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=f".tmp{target.suffix}")
    tmp = Path(name)
    try:
        os.fchmod(fd, _mode_for(target))      # mkstemp makes it 0600; give it the mode open() would
    except (OSError, AttributeError):  # pragma: no cover - no fchmod (Windows)
        pass
    finally:
        os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(target.parent)


def atomic_write(path: str | Path, data: bytes | str, *, encoding: str = "utf-8") -> None:
    """Write ``data`` (text is encoded with ``encoding``) to ``path`` atomically."""
    raw = data.encode(encoding) if isinstance(data, str) else data
    with atomic_path(path) as tmp:
        tmp.write_bytes(raw)


def check_out_dir(path: str | Path, option: str = "--out") -> Path:
    """Create directory ``path`` (and its parents) if needed and check that a file can be written
    in it; raise :class:`OutputError` (naming ``option`` and the path) otherwise."""
    d = Path(path)
    if d.exists() and not d.is_dir():
        raise OutputError(f"{option} {path}: exists and is not a directory; give a directory (it is created "
                          "if missing)")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot create the directory ({exc.strerror or exc})") from None
    try:
        fd, probe = tempfile.mkstemp(dir=d, prefix=".synth-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot write in the directory ({exc.strerror or exc})") from None
    return d


def _safe_relative(rel: str) -> str | None:
    """``rel`` as a normalized relative POSIX path inside the directory, or None if it escapes it."""
    p = PurePosixPath(rel)
    if p.is_absolute() or not p.parts or any(part in ("", ".", "..") for part in p.parts):
        return None
    return p.as_posix()


class OutputDir:
    """An output directory of one run of ``group``; see the module docstring.

    Parameters
    ----------
    path : str or Path
        The directory (created if missing).
    group : str
        Which run this is (``"sweep"``, ``"compare"``, ``"simulate box-on-table-qp"``, ...): the
        previous run of the same group has its files removed now.
    option : str
        The command-line option named in errors.
    keep : iterable of str
        Files of the previous run to keep (and carry over to this run), e.g. the records of a
        sweep being resumed.
    """

    def __init__(self, path: str | Path, group: str, *, option: str = "--out", keep: Iterable[str] = ()) -> None:
        self.root = check_out_dir(path, option)
        self.option = option
        self.group = group
        self._files: list[str] = []
        groups = self._read()
        keep_set = set(keep)
        for rel in groups.get(group, []):
            safe = _safe_relative(rel)
            if safe is None:
                continue
            if safe in keep_set:
                self._files.append(safe)
                continue
            f = self.root / safe
            if f.is_file() or f.is_symlink():
                try:
                    f.unlink()
                except OSError as exc:
                    raise OutputError(f"{option} {path}: cannot remove the previous run's {safe} "
                                      f"({exc.strerror or exc})") from None
        self._groups = groups
        self._save()

    def _read(self) -> dict[str, list[str]]:
        try:
            doc = json.loads((self.root / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        groups = doc.get("groups") if isinstance(doc, dict) else None
        if not isinstance(groups, dict):
            return {}
        return {str(g): [str(x) for x in v] for g, v in groups.items() if isinstance(v, list)}

    def _save(self) -> None:
        from synth._version import __version__

        self._groups[self.group] = list(self._files)
        doc = {"synth": __version__, "note": "files written by synth, per run; a new run of a group removes the "
               "files listed for it", "groups": self._groups}
        try:
            atomic_write(self.root / MANIFEST, json.dumps(doc, indent=1) + "\n")
        except OSError as exc:
            raise OutputError(f"{self.option} {self.root}: cannot write {MANIFEST} ({exc.strerror or exc})") from None

    @property
    def files(self) -> list[str]:
        """The files of this run so far, relative to the directory."""
        return list(self._files)

    def path(self, rel: str) -> Path:
        """Register ``rel`` (a relative path, e.g. ``img/x.png``) as a file of this run (in the manifest
        before it is written, so an interrupted run's files are known) and return its full path."""
        safe = _safe_relative(rel)
        if safe is None:
            raise ValueError(f"output file name must be relative and inside the directory, got {rel!r}")
        if safe not in self._files:
            self._files.append(safe)
            self._save()
        full = self.root / safe
        full.parent.mkdir(parents=True, exist_ok=True)
        return full

    @contextlib.contextmanager
    def atomic(self, rel: str) -> Iterator[Path]:
        """``with out.atomic("a.png") as tmp: fig.savefig(tmp)``: register ``rel`` and write it atomically."""
        target = self.path(rel)
        try:
            with atomic_path(target) as tmp:
                yield tmp
        except OSError as exc:
            raise OutputError(f"{self.option} {self.root}: cannot write {rel} ({exc.strerror or exc})") from None

    def write_bytes(self, rel: str, data: bytes) -> Path:
        """Write ``data`` to ``rel`` atomically; returns the full path."""
        with self.atomic(rel) as tmp:
            tmp.write_bytes(data)
        return self.root / rel

    def write_text(self, rel: str, text: str) -> Path:
        """Write ``text`` (UTF-8) to ``rel`` atomically; returns the full path."""
        return self.write_bytes(rel, text.encode("utf-8"))
