"""glide's cache: one folder trusted the way ssh trusts its keys, content-hash names, and entries glide
sealed itself, verified whenever they are read.

Built FMUs (Python-based and native), compiled kernel libraries and report page data are kept in the cache
folder (``$GLIDE_CACHE``, else ``$XDG_CACHE_HOME/glide`` or ``~/.cache/glide``), each under a name that
contains a hash of what it was built from (its sources, data, compiler and flags).

The trust model (docs/guide/security.md):

* **The folder.** The cache is used only when it, and every folder on the path from it to an entry, is owned
  by the user running glide and writable by nobody else (no group or other write bit). A cache folder that is
  not (another user's, a world-writable ``/tmp`` folder) is refused with one warning, and glide falls back to
  a private temporary cache (a ``mkdtemp`` folder, mode 0700, removed at exit; ``$GLIDE_CACHE`` is pointed at
  it for the worker processes). Missing folders are created with mode 0700.
* **No links.** Every component from the cache folder to an entry is examined without following links
  (``lstat``); a symbolic link anywhere inside the cache refuses the entry the same way (one warning, the
  private cache). glide never follows or deletes a link it finds there.
* **Seals only glide can make.** Every cached file is sealed by ``<file>.sha256``: the SHA-256 of its bytes
  and an HMAC-SHA256 of the file's name (which holds the hash of what built it) and that hash, keyed by a
  secret of 32 random bytes in ``<cache>/.seal-key`` (mode 0600, created once). A file whose seal is missing,
  whose bytes do not match, or whose HMAC is not the one of this key (a file replaced and its hash
  recomputed: without the key nobody can recompute the HMAC) is not returned: it is removed with one warning
  and rebuilt by glide from its own sources. A cached folder (a report page's files) is sealed the same way by
  one manifest, ``MANIFEST.sha256``, listing every file with its hash, and its HMAC.
"""

from __future__ import annotations

import atexit
import hashlib
import hmac
import logging
import os
import shutil
import stat
import tempfile
from pathlib import Path

from .output import write_atomic
from .paths import under

log = logging.getLogger(__name__)
SEAL_SUFFIX = ".sha256"
MANIFEST = "MANIFEST.sha256"
KEY_FILE = ".seal-key"
KEY_BYTES = 32
_TAG = b"glide-cache-seal-v2\0"

_fallback: dict = {}
_warned: set = set()


def _configured() -> Path:
    env = os.environ.get("GLIDE_CACHE")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "glide"


def _folder_problem(st: os.stat_result) -> str | None:
    """Why a folder with this ``lstat`` may not hold cache entries, or None."""
    if stat.S_ISLNK(st.st_mode):
        return "it is a symbolic link"
    if not stat.S_ISDIR(st.st_mode):
        return "it is not a folder"
    if st.st_uid != os.getuid():
        return f"it is owned by user id {st.st_uid}, not by you ({os.getuid()})"
    if st.st_mode & 0o022:
        who = {0o022: "group and others", 0o002: "others", 0o020: "group"}[st.st_mode & 0o022]
        return f"it is writable by {who} (mode {stat.S_IMODE(st.st_mode):o}; fix: chmod go-w)"
    return None


def _root_problem(root: Path) -> str | None:
    try:
        if not os.path.lexists(root):
            os.makedirs(root, mode=0o700, exist_ok=True)
        st = os.stat(root)  # the root itself may be a link (to a folder that must be trusted)
    except OSError as exc:
        return f"it cannot be created or opened ({exc.strerror or exc})"
    why = _folder_problem(st)
    if why is None:
        try:
            k = os.lstat(os.path.join(root, KEY_FILE))
        except FileNotFoundError:
            return None
        if not (stat.S_ISREG(k.st_mode) and k.st_uid == os.getuid() and not k.st_mode & 0o077
                and k.st_size == KEY_BYTES):
            why = f"its seal key {KEY_FILE} is not a {KEY_BYTES}-byte file of yours that only you can read"
    return why


def _refuse(where, why: str) -> Path:
    """One warning, then the private temporary cache (made once per process)."""
    key = (str(where), why)
    if key not in _warned:
        _warned.add(key)
        log.warning("the cache %s is not used: %s; glide uses a private temporary cache instead (fix the "
                    "folder, or set GLIDE_CACHE to a folder of yours that only you can write)", where, why)
    return private_cache()


def private_cache() -> Path:
    """The private temporary cache of this process tree (mode 0700, removed when the process that made it
    exits); ``$GLIDE_CACHE`` points at it from then on, so worker processes share it."""
    root = _fallback.get("root")
    if root is None or not root.is_dir():
        root = Path(tempfile.mkdtemp(prefix="glide-cache-"))
        _fallback["root"] = root
        pid = os.getpid()
        atexit.register(lambda: os.getpid() == pid and shutil.rmtree(root, ignore_errors=True))
    os.environ["GLIDE_CACHE"] = str(root)
    return root


def cache_dir() -> Path:
    """Where glide keeps what it builds for reuse: ``$GLIDE_CACHE``, else ``~/.cache/glide``
    (``$XDG_CACHE_HOME/glide``), when that folder is yours and only you can write it; else (one warning) a
    private temporary cache."""
    root = _configured()
    why = _root_problem(root)
    if why is not None:
        return _refuse(root, why)
    return Path(os.path.realpath(root))


def _checked(root: Path, names) -> tuple[Path | None, Path, str]:
    """(``root/names...``, ``root``, "") when no existing component below ``root`` is a link or a folder someone
    else can write (and an existing last component is a regular file or folder of yours); else (None, the
    component, why). Nothing is followed: every component is examined with ``lstat``."""
    rel = [q for n in names for q in Path(str(n)).parts]
    if any(q in ("..", "/") for q in rel) or any(Path(str(n)).is_absolute() for n in names):
        under(root, *names)  # refused there, with its message
    cur = root
    for i, part in enumerate(rel):
        cur = cur / part
        try:
            st = os.lstat(cur)
        except FileNotFoundError:
            break
        if i < len(rel) - 1 or stat.S_ISDIR(st.st_mode) or stat.S_ISLNK(st.st_mode):
            why = _folder_problem(st)
        elif not stat.S_ISREG(st.st_mode):
            why = "it is not a regular file"
        elif st.st_uid != os.getuid():
            why = f"it is owned by user id {st.st_uid}, not by you"
        elif st.st_mode & 0o022:
            why = "it is writable by group or others"
        else:
            why = None
        if why is not None:
            return None, cur, why
    return under(root, *names), root, ""


def entry(*names) -> Path:
    """A path in the cache folder from names glide made: refused if it would resolve outside it, and (one
    warning, then the same names in the private temporary cache) if a component of it below the cache folder
    is a symbolic link, a folder someone else can write, or not a regular file of yours."""
    path, where, why = _checked(cache_dir(), names)
    if path is None:
        path, _, _ = _checked(_refuse(where, why), names)
        if path is None:  # the private cache is glide's own: nothing in it can be refused
            raise OSError(f"the private cache holds a link or a foreign file: {where}")
    return path


def make_folder(path) -> Path:
    """Create a cache folder (mode 0700, parents too) and return it."""
    os.makedirs(path, mode=0o700, exist_ok=True)
    return Path(path)


def content_hash(*parts: str, digits: int = 8) -> str:
    """The first ``digits`` hex digits of a SHA-256 of the texts ``parts`` (NUL-separated)."""
    h = hashlib.sha256()
    for p in parts:
        h.update(p.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()[:digits]


def _open_nofollow(path) -> int:
    return os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0))


def file_sha256(path) -> str:
    """SHA-256 (hex) of a file's bytes (a symbolic link is not followed: OSError)."""
    h = hashlib.sha256()
    fd = _open_nofollow(path)
    with os.fdopen(fd, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _key() -> bytes:
    """The cache's secret seal key (``<cache>/.seal-key``, 32 random bytes, mode 0600, made once)."""
    root = cache_dir()
    path = root / KEY_FILE
    for _ in range(3):
        try:
            fd = _open_nofollow(path)
        except FileNotFoundError:
            fd_tmp, tmp = tempfile.mkstemp(prefix=".seal-key.", dir=root)  # mode 0600
            try:
                with os.fdopen(fd_tmp, "wb") as fh:
                    fh.write(os.urandom(KEY_BYTES))
                try:
                    os.link(tmp, path)  # atomic: the key is complete when it appears; a racing writer's wins
                except FileExistsError:
                    pass
                except OSError:  # a file system without hard links: a rename, complete when it appears too
                    os.replace(tmp, path)
            finally:
                if os.path.lexists(tmp):
                    os.unlink(tmp)
            continue
        except OSError as exc:
            _refuse(path, f"its seal key cannot be opened ({exc.strerror or exc})")
            root = cache_dir()
            path = root / KEY_FILE
            continue
        with os.fdopen(fd, "rb") as fh:
            st = os.fstat(fh.fileno())
            data = fh.read(KEY_BYTES + 1)
        if (stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o077
                and len(data) == KEY_BYTES):
            return data
        _refuse(path, "its seal key is not a 32-byte file that only you can read")
        root = cache_dir()
        path = root / KEY_FILE
    raise OSError("no usable seal key in the cache")


def _mac(name: str, digest: str) -> str:
    return hmac.new(_key(), _TAG + name.encode("utf-8") + b"\0" + digest.encode("ascii"), hashlib.sha256).hexdigest()


def seal(path) -> Path:
    """Write ``<path>.sha256``: the hash of the file ``path`` and the HMAC of its name and hash under the cache's
    seal key (call after the file is complete; only glide, which holds the key, can make a seal)."""
    path = Path(path)
    digest = file_sha256(path)
    mark = write_atomic(path.with_name(path.name + SEAL_SUFFIX), f"{digest} {_mac(path.name, digest)}\n")
    _only_yours(path, mark)
    return path


def _only_yours(*paths) -> None:
    """Take group and other write off ``paths`` and off the folders between them and the cache's root: files and
    folders are made with the process's umask, and under umask 002 the trust check would refuse glide's own
    entries as writable by the group."""
    root = Path(os.path.realpath(cache_dir()))
    todo = list(paths)
    for p in paths:
        q = Path(os.path.realpath(Path(p).parent))
        while q != root and root in q.parents:
            todo.append(q)
            q = q.parent
    for p in todo:
        try:
            st = os.lstat(p)
            if st.st_uid == os.getuid() and not stat.S_ISLNK(st.st_mode) and st.st_mode & 0o022:
                os.chmod(p, stat.S_IMODE(st.st_mode) & ~0o022)
        except OSError:
            pass  # the trust check that reads the entry says what is wrong with it


def _unlink(p: Path) -> None:
    """Remove a file or a folder glide made, never a link's target (a link itself is left alone)."""
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(st.st_mode):
        return
    if stat.S_ISDIR(st.st_mode):
        shutil.rmtree(p, ignore_errors=True)  # rmtree does not follow links inside
    else:
        p.unlink(missing_ok=True)


def _discard(paths, why: str) -> None:
    log.warning("cache entry %s %s; it is removed and rebuilt", paths[0], why)
    for p in paths:
        _unlink(Path(p))


def verified(path) -> bool:
    """True when the cached file ``path`` exists, is a regular file (not a link) and matches its seal (its hash
    and the HMAC only this cache's key makes); a file that does not is removed (one warning) and False is
    returned, so that the caller rebuilds it."""
    path = Path(path)
    stamp = path.with_name(path.name + SEAL_SUFFIX)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        _unlink(stamp)
        return False
    if not stat.S_ISREG(st.st_mode):
        log.warning("cache entry %s is not a regular file (a link or a folder); it is not used", path)
        return False
    try:
        with os.fdopen(_open_nofollow(stamp), "rb") as fh:  # a seal that is a link is no seal
            digest, mac = (fh.read(4096).decode("ascii").split() + ["", ""])[:2]
        sealed = bool(digest)
    except (OSError, UnicodeDecodeError):
        sealed, digest, mac = False, "", ""
    try:
        ok = sealed and digest == file_sha256(path) and hmac.compare_digest(mac, _mac(path.name, digest))
    except OSError:
        ok = False
    if not ok:
        if not sealed:
            why = "has no seal"
        elif digest != _safe_sha(path):
            why = "does not match its hash (corrupt)"
        else:
            why = ("does not match its hash: its seal was not made by glide with this cache's key (tampered, or "
                   "sealed by an older glide)")
        _discard([path, stamp], why)
    return ok


def _safe_sha(path) -> str:
    try:
        return file_sha256(path)
    except OSError:
        return ""


def _walk(folder: Path) -> tuple[list[Path], list[Path]]:
    """(regular files but the manifest, anything else: links, devices), links not followed."""
    files, other = [], []
    for dirpath, dirs, names in os.walk(folder):
        for n in list(dirs):
            if os.path.islink(os.path.join(dirpath, n)):
                other.append(Path(dirpath) / n)
                dirs.remove(n)
        for n in names:
            p = Path(dirpath) / n
            if stat.S_ISREG(os.lstat(p).st_mode):
                if p != folder / MANIFEST:
                    files.append(p)
            else:
                other.append(p)
    return sorted(files), other


def _files(folder: Path) -> list[Path]:
    return _walk(Path(folder))[0]


def seal_folder(folder) -> Path:
    """Write the folder's manifest (every file's relative name and hash, then the HMAC of that list)."""
    folder = Path(folder)
    body = "".join(f"{file_sha256(p)}  {p.relative_to(folder).as_posix()}\n" for p in _files(folder))
    write_atomic(folder / MANIFEST, body + f"hmac {_mac(MANIFEST, hashlib.sha256(body.encode()).hexdigest())}\n")
    return folder


def folder_verified(folder) -> bool:
    """True when the cached ``folder`` holds no link, every file matches its manifest, no file is missing or
    extra, and the manifest's HMAC is this cache's; otherwise the folder is removed (one warning) and False is
    returned."""
    folder = Path(folder)
    try:
        if not stat.S_ISDIR(os.lstat(folder).st_mode):
            return False
    except FileNotFoundError:
        return False
    try:
        fd = _open_nofollow(folder / MANIFEST)
        with os.fdopen(fd, "rb") as fh:
            text = fh.read().decode("utf-8")
        body, _, last = text.rstrip("\n").rpartition("\n")
        body = body + "\n" if body else ""
        if not last.startswith("hmac "):
            raise ValueError
        listed = {}
        for line in body.splitlines():
            digest, _, name = line.partition("  ")
            listed[name] = digest
        files, other = _walk(folder)
        present = {p.relative_to(folder).as_posix(): p for p in files}
        ok = (not other and set(listed) == set(present)
              and all(file_sha256(p) == listed[n] for n, p in present.items()))
        why = ("holds a link or a special file" if other else
               "does not match its manifest (a file is corrupt, missing or extra)")
        if ok and not hmac.compare_digest(last[5:], _mac(MANIFEST, hashlib.sha256(body.encode()).hexdigest())):
            ok, why = False, "does not match its manifest: the manifest was not sealed by glide with this cache's key"
    except (OSError, UnicodeDecodeError, ValueError):
        ok, why = False, "has no manifest"
    if not ok:
        _discard([folder], why)
    return ok
