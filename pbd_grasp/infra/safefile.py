"""Files created without following links, and only inside the folder the user named.

A folder the user names (``--out DIR``, a bag folder, a snapshot folder) is trusted as named: its own
path may go through links. Nothing *inside* it is: bag folders travel as tarballs and git trees, which
keep symlinks, so a planted ``logs/player.log -> ~/.bashrc`` or ``metadata.yaml.tmp -> ../x`` must
never be written through. Every name below the named folder is walked with ``O_NOFOLLOW`` from a
descriptor of its parent (``openat``), folders are made there with ``mkdirat``, and files are either

- created fresh (:func:`create`: ``O_CREAT | O_EXCL | O_NOFOLLOW``; ``replace=True`` first unlinks
  the old entry, so neither a symlink nor a hard link to another file is ever written through), or
- written whole to a fresh temp file in the same folder and renamed over the name (:func:`atomic`,
  :func:`write`): a rename replaces a link, it never follows it; a reader sees the old or the new file.

This is what rosbag2 gets from creating its files with ``O_EXCL``, applied to every file the project
writes. Reading goes through :func:`inside`: a relative name from a file (a bag's ``metadata.yaml``)
that leads out of its folder, by ``..``, an absolute path or a link, is refused with the reason.
"""
from __future__ import annotations

import contextlib
import errno
import io
import os
import secrets
from pathlib import Path
from typing import BinaryIO, Callable, Iterator

_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC
_NEW_FILE_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
FILE_MODE = 0o666  # before the umask, as open() does
FOLDER_MODE = 0o777


class UnsafePathError(OSError):
    """A path leads out of its folder or through a link; the message names the path and why."""

    def __init__(self, path: Path | str, reason: str):
        super().__init__(errno.ELOOP, f"{path}: {reason}")
        self.path, self.reason = Path(path), reason

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


def _parts(root: Path, path: Path) -> tuple[str, ...]:
    """The names of ``path`` below ``root`` (``path`` is ``root / ...``); refuses ``..``."""
    path = Path(path)
    here, whole = Path(root).parts, path.parts
    if whole[:len(here)] != here:
        here = Path(os.path.abspath(root)).parts
        whole = (path if path.is_absolute() else Path.cwd() / path).parts
    if whole[:len(here)] != here:
        raise UnsafePathError(path, f"not inside the folder {root}")
    rest = whole[len(here):]
    if ".." in rest:
        raise UnsafePathError(path, f"leads out of the folder {root} ('..')")
    return rest


def _open_root(root: Path, create: bool) -> int:
    """A descriptor of the named folder (made with its parents when ``create``; its own path may use links)."""
    if create:
        os.makedirs(root, mode=FOLDER_MODE, exist_ok=True)
    try:
        return os.open(root, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except NotADirectoryError:
        raise UnsafePathError(root, "not a folder") from None


def _walk(fd: int, names: tuple[str, ...], shown: Path, create: bool) -> int:
    """Descend ``names`` from folder ``fd`` (consumed) without following links; a descriptor of the last."""
    for name in names:
        shown = shown / name
        try:
            if create:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(name, FOLDER_MODE, dir_fd=fd)
            child = os.open(name, _DIR_FLAGS, dir_fd=fd)
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.ENOTDIR):
                raise UnsafePathError(shown, "a link or not a folder; refusing to write through it "
                                             "(remove it, or choose another folder)") from None
            raise
        finally:
            os.close(fd)
        fd = child
    return fd


@contextlib.contextmanager
def _parent_fd(path: Path, root: Path | None, create: bool) -> Iterator[tuple[int, str]]:
    """(descriptor of the folder that holds ``path``, its file name), walked safely from ``root``."""
    path = Path(path)
    root = Path(root) if root is not None else path.parent
    parts = _parts(root, path)
    if not parts:
        raise UnsafePathError(path, "names the folder itself, not a file in it")
    fd = _walk(_open_root(root, create), parts[:-1], root, create)
    try:
        yield fd, parts[-1]
    finally:
        os.close(fd)


def folder(path: Path | str, root: Path | str | None = None) -> Path:
    """Make the folder ``path`` (and its parents below ``root``) without following a link below
    ``root`` (default: ``path`` itself is the named folder); returns ``path``.

    Raises:
        UnsafePathError: a name below ``root`` is a link or a file, or ``path`` is not inside ``root``.
    """
    path = Path(path)
    root = Path(root) if root is not None else path
    os.close(_walk(_open_root(root, True), _parts(root, path), root, True))
    return path


def create(path: Path | str, *, root: Path | str | None = None, replace: bool = False,
           append: bool = False) -> BinaryIO:
    """A new file at ``path`` opened for binary writing, never through a link.

    Args:
        path: the file; its folders below ``root`` are made as needed.
        root: the folder the user named (default: ``path``'s folder); ``path`` must be inside it.
        replace: remove an existing entry of that name first (its target, if a link, is untouched);
            otherwise an existing name raises FileExistsError.
        append: keep an existing regular file and append to it (still refused if it is a link).

    Raises:
        UnsafePathError: the name or a folder on the way is a link, or ``path`` leads out of ``root``.
        FileExistsError: the name exists and neither ``replace`` nor ``append``.
    """
    with _parent_fd(Path(path), None if root is None else Path(root), True) as (fd, name):
        flags = _NEW_FILE_FLAGS
        if append:
            flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW | os.O_CLOEXEC
        elif replace:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(name, dir_fd=fd)
        try:
            handle = os.open(name, flags, FILE_MODE, dir_fd=fd)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise UnsafePathError(path, "a link; refusing to write through it (remove it, or choose "
                                            "another folder)") from None
            raise
    return os.fdopen(handle, "ab" if append else "wb")


@contextlib.contextmanager
def atomic(path: Path | str, *, root: Path | str | None = None) -> Iterator[BinaryIO]:
    """Write ``path`` whole or not at all: yields a fresh temp file in its folder, renamed over
    ``path`` when the block ends without an exception (removed otherwise). An existing ``path`` that
    is a link is replaced by the file, its target untouched.

    Raises:
        UnsafePathError: a folder on the way is a link, or ``path`` leads out of ``root``.
    """
    with _parent_fd(Path(path), None if root is None else Path(root), True) as (fd, name):
        tmp = f".{name}.{secrets.token_hex(4)}.tmp"
        handle = os.open(tmp, _NEW_FILE_FLAGS, FILE_MODE, dir_fd=fd)
        try:
            with os.fdopen(handle, "wb") as f:
                yield f
            os.replace(tmp, name, src_dir_fd=fd, dst_dir_fd=fd)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=fd)
            raise


def write(path: Path | str, data: bytes | str, *, root: Path | str | None = None) -> Path:
    """Write ``data`` (str as UTF-8) to ``path`` with :func:`atomic`; returns ``path``."""
    with atomic(path, root=root) as f:
        f.write(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)


def save(path: Path | str, saver: Callable[[BinaryIO], object], *, root: Path | str | None = None) -> Path:
    """``saver(file)`` into ``path`` with :func:`atomic` (``figure.savefig`` with a format, ``np.savez``)."""
    with atomic(path, root=root) as f:
        saver(f)
    return Path(path)


def figure(fig, path: Path | str, *, root: Path | str | None = None, **savefig_kwargs) -> Path:
    """``fig.savefig`` (a matplotlib Figure) into ``path`` with :func:`atomic`, the format from its suffix."""
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    return save(path, lambda f: fig.savefig(f, format=fmt, **savefig_kwargs), root=root)


def npz(path: Path | str, arrays: dict, *, compressed: bool = False, root: Path | str | None = None) -> Path:
    """``numpy.savez`` (or ``savez_compressed``) of ``arrays`` into ``path`` with :func:`atomic`; like
    numpy, ``.npz`` is appended to a name without it. Returns the path written."""
    import numpy as np

    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    return save(path, lambda f: (np.savez_compressed if compressed else np.savez)(f, **arrays), root=root)


def text(path: Path | str, writer: Callable[[io.StringIO], object], *, root: Path | str | None = None) -> Path:
    """``writer(text_stream)`` (``csv.writer``...) then the text into ``path`` as UTF-8 with :func:`atomic`."""
    buffer = io.StringIO(newline="")
    writer(buffer)
    return write(path, buffer.getvalue(), root=root)


def inside(root: Path | str, name: str | Path) -> Path:
    """``root / name`` for reading, refused unless it stays inside ``root`` (links resolved).

    Raises:
        UnsafePathError: ``name`` is absolute, uses ``..`` or resolves (through a link) outside ``root``.
    """
    root, name = Path(root), Path(name)
    if name.is_absolute():
        raise UnsafePathError(name, f"an absolute path; a file of {root} must be named relative to it")
    if ".." in name.parts:
        raise UnsafePathError(root / name, f"leads out of the folder {root} ('..')")
    path = root / name
    real_root = root.resolve()
    if not path.resolve().is_relative_to(real_root):
        raise UnsafePathError(path, f"a link to {path.resolve()}, outside the folder {root}")
    return path

