"""Reading and writing files at the program's edge: bounded reads, writes that destroy nothing.

Reading (:func:`read_bytes`, :func:`read_text`) takes a regular file of at most
:data:`MAX_FILE_BYTES`, found through any symbolic links; a directory, a FIFO, a device or a
socket is refused by name before it is opened, so a FIFO cannot block and ``/dev/zero`` cannot
fill the memory. A loop of links, a missing file or one that cannot be read is an
:class:`~motionkit.errors.InputError`.

Writing (:func:`replace`, :func:`write_text`) goes to a temporary file in the target's own
folder, flushed to disk, then renamed over the target in one step: a crash or a kill leaves the
old file or the new one, never half of either. A target that is a symbolic link is written
through, to the file it names, as ``cp`` does; a target that exists and is not a regular file (a
device, a directory) is refused, never replaced. A new file gets the mode the user's umask gives
(0644 under the usual 022); a replaced file keeps its own.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

from motionkit.errors import InputError

MAX_FILE_BYTES = 8 * 1024 * 1024  # any one motion, robot, CSV or .mtn file: far above any real one

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    """What a file of ``mode`` is, when it is not a regular file ('' when it is one)."""
    return next((name for test, name in _KINDS if test(mode)), "" if stat.S_ISREG(mode) else "not a regular file")


def _os_message(err: OSError) -> str:
    if err.errno == errno.ELOOP:
        return "a loop of symbolic links"
    return err.strerror or type(err).__name__


def resolve(path: Path) -> Path:
    """``path`` made absolute with its links followed as far as they go (a loop of links is left
    for the reading to report); InputError for a name no file can have."""
    if "\0" in str(path):
        raise InputError(f"{str(path)!r}: a file name cannot hold a NUL character")
    return Path(os.path.realpath(path))


def _stat(path: Path, what: str) -> os.stat_result | None:
    """``path``'s status through its links; None when it does not exist."""
    if "\0" in str(path):
        raise InputError(f"{str(path)!r}: a file name cannot hold a NUL character")
    try:
        return path.stat()
    except FileNotFoundError:
        return None
    except OSError as err:
        raise InputError(f"{path}: cannot reach the {what}: {_os_message(err)}") from None


def read_bytes(path: Path, what: str = "file", limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; InputError naming ``path`` otherwise."""
    status = _stat(path, what)
    if status is None:
        raise InputError(f"{path}: {what} not found")
    kind = _kind(status.st_mode)
    if kind:
        raise InputError(f"{path}: the {what} is {kind}, not a regular file")
    if status.st_size > limit:
        raise InputError(f"{path}: the {what} is {status.st_size:,} bytes; at most {limit:,} are read")
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as err:
        raise InputError(f"{path}: cannot read the {what}: {_os_message(err)}") from None
    if len(data) > limit:  # it grew while we looked
        raise InputError(f"{path}: the {what} is more than {limit:,} bytes; at most {limit:,} are read")
    _note_read(path, status)
    return data


# The files a command has read (by device and inode, so a link or a second name of one is the
# same file), while :func:`guarding_inputs` is on: an output may not be one of them.
_READ: ContextVar[dict[tuple[int, int], Path] | None] = ContextVar("motionkit_read", default=None)


@contextmanager
def guarding_inputs() -> Iterator[None]:
    """Within it, every file read through this module is noted, and :func:`output_target`
    refuses to write over one (as ``cp`` refuses "are the same file"). The command line runs
    every command inside it; a library caller may rewrite the files it read."""
    token = _READ.set({})
    try:
        yield
    finally:
        _READ.reset(token)


def _note_read(path: Path, status: os.stat_result) -> None:
    read = _READ.get()
    if read is not None:
        read.setdefault((status.st_dev, status.st_ino), path)


def read_text(path: Path, what: str = "file", limit: int = MAX_FILE_BYTES) -> str:
    """A regular file's text (UTF-8, a byte-order mark allowed); InputError when it is not UTF-8."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: the {what} is not UTF-8 text (byte {err.start})") from None


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def beside(path: Path, reference: str) -> Path:
    """What ``reference``, a path written in the file ``path``, names: relative to where the file
    itself is (through any links to it), so a file means the same however it is reached."""
    return resolve(resolve(path).parent / reference)


def output_target(path: Path) -> Path:
    """Where writing ``path`` lands: the file a link names, checked to be a regular file in an
    existing folder (or not yet there). InputError for anything else."""
    target = resolve(path)
    status = _stat(target, "output")
    if status is not None and _kind(status.st_mode):
        raise InputError(f"{path}: is {_kind(status.st_mode)}; motionkit writes regular files only")
    read = _READ.get()
    if status is not None and read is not None and (status.st_dev, status.st_ino) in read:
        source = read[(status.st_dev, status.st_ino)]
        same = "" if resolve(source) == target and str(source) == str(path) else f" ({source})"
        raise InputError(
            f"{path}: is a file this command reads{same}, and an output must not overwrite an input; write it elsewhere"
        )
    folder = target.parent
    folder_status = _stat(folder, "output's folder")
    if folder_status is None:
        raise InputError(f"{path}: the folder {folder} does not exist")
    if not stat.S_ISDIR(folder_status.st_mode):
        raise InputError(f"{path}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):  # known before any work is done, not after it
        raise InputError(f"{path}: cannot write in {folder}: permission denied")
    return target


@contextmanager
def replace(path: Path) -> Iterator[Path]:
    """A temporary path to write in full; on leaving without an error it becomes ``path``.

    The temporary file is in the target's folder (a rename within one file system is atomic),
    it is flushed to disk before the rename, and it is removed if anything fails.
    """
    import tempfile  # here: at import it would add a tenth to `import motionkit`

    target = output_target(path)
    existing = _stat(target, "output")
    try:
        handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    except OSError as err:
        raise InputError(f"{path}: cannot write in {target.parent}: {_os_message(err)}") from None
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        with temporary.open("rb+") as written:
            os.fsync(written.fileno())
        os.chmod(temporary, stat.S_IMODE(existing.st_mode) if existing is not None else 0o666 & ~_umask())
        os.replace(temporary, target)
    except OSError as err:
        raise InputError(f"{path}: cannot write: {_os_message(err)}") from None
    finally:
        temporary.unlink(missing_ok=True)  # gone already when it took the name


def write_text(path: Path, text: str) -> None:
    """``text`` (UTF-8) as the whole of ``path``, atomically (see :func:`replace`)."""
    with replace(path) as temporary:
        temporary.write_text(text, encoding="utf-8")


SHIPPED_PACKAGE = "motionkit._profiles"  # profiles/ of the checkout, installed as package data (not
# "motionkit.shipped": importing a package of that name would put it over the function motionkit.shipped)


def shipped(name: str = "") -> Path:
    """A robot or motion shipped with motionkit, e.g. ``shipped("hexapod/robot.toml")``, as a
    file on disk (the folder of them all for ``""``), wherever motionkit is installed.

    Raises
    ------
    InputError
        No such shipped file (the message lists the robots there are).
    """
    from importlib import resources

    root = resources.files(SHIPPED_PACKAGE)
    if not isinstance(root, Path):  # installed in a zip: no file to hand a loader
        raise InputError(f"the shipped profiles are not files on disk here ({root}); install motionkit unzipped")
    found = root / name
    if not found.exists() or ".." in Path(name).parts:
        robots = ", ".join(sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("_")))
        raise InputError(f"no shipped file {name!r}; the shipped robots are {robots}")
    return found


def shipped_files() -> list[Path]:
    """Every shipped file (robots, motions, URDFs, their sources and licences), relative to
    :func:`shipped`'s folder, in order."""
    root = shipped()
    return sorted(
        p.relative_to(root)
        for p in root.rglob("*")
        if p.is_file() and p.parts[-2] != "__pycache__" and p.suffix != ".py"
    )


def copy_shipped(folder: Path) -> list[Path]:
    """The shipped files copied into ``folder`` (made if need be), each robot a folder of its own
    as in the checkout's profiles/; the files written. Nothing is written when one of them is
    there already (an InputError names it): a copy never replaces a file."""
    root = shipped()
    names = shipped_files()
    there = next((folder / n for n in names if os.path.lexists(folder / n)), None)
    if there is not None:
        raise InputError(f"{there} is there already: copy into a new folder (nothing was written)")
    written = []
    for name in names:
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        with replace(folder / name) as temporary:
            temporary.write_bytes((root / name).read_bytes())
        written.append(folder / name)
    return written
