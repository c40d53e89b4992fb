"""A pseudo-terminal that stands in for a serial device (used by the servo and board emulators).

The emulator owns the master side; the program under test opens the slave device path like a
real serial port. The slave is put in raw mode and one slave descriptor is kept open for the
port's lifetime (otherwise reading the master raises EIO). EIO is treated as "port closed".
An optional stable ``link_path`` (a symlink to the current slave) lets tests simulate a device
that vanishes (``close()`` removes the link) and comes back under the same name (``reopen()``).
"""

from __future__ import annotations

import errno
import os
import select
import threading
import tty
from pathlib import Path


class PtyPort:
    """Master side of a pty. Thread-safe for one reader plus writers."""

    def __init__(self, link_path: str | os.PathLike | None = None):
        self._link = Path(link_path) if link_path is not None else None
        self._lock = threading.Lock()
        self._tombstones: list[int] = []  # closed descriptors kept reserved (see close())
        self._master = -1
        self._slave = -1
        self._open()

    def _open(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        if self._link is not None:
            tmp = self._link.with_name(self._link.name + ".tmp")
            tmp.unlink(missing_ok=True)
            tmp.symlink_to(os.ttyname(slave))
            os.replace(tmp, self._link)

    @property
    def slave_name(self) -> str:
        """The /dev/pts/N path of the current slave ('' when closed)."""
        return os.ttyname(self._slave) if self._slave >= 0 else ""

    @property
    def path(self) -> str:
        """The path a client should open: the link if one was given, else the slave name."""
        return str(self._link) if self._link is not None else self.slave_name

    @property
    def is_open(self) -> bool:
        return self._master >= 0

    def read(self, timeout: float) -> bytes | None:
        """Bytes written by the client within ``timeout`` s (b"" if none), None if closed."""
        master = self._master
        if master < 0:
            return None
        try:
            ready, _, _ = select.select([master], [], [], timeout)
            if not ready:
                return b""
            return os.read(master, 4096)
        except BlockingIOError:
            return b""
        except (OSError, ValueError) as e:
            if isinstance(e, OSError) and e.errno not in (errno.EIO, errno.EBADF):
                raise
            return None

    def write(self, data: bytes) -> bool:
        """Write to the client; drops what does not fit (nobody reading). False if closed."""
        with self._lock:
            if self._master < 0:
                return False
            try:
                view = memoryview(bytes(data))
                while view:
                    n = os.write(self._master, view)
                    view = view[n:]
            except BlockingIOError:
                pass
            except OSError as e:
                if e.errno not in (errno.EIO, errno.EBADF):
                    raise
                return False
            return True

    def close(self) -> None:
        """Close both sides; the client sees the device vanish (the link is removed).

        The emulator's I/O thread may be inside `read()` on the old descriptor, so the numbers
        are not released: each is re-pointed at /dev/null (which closes the pty) and kept until
        this object goes away. Releasing them let the next open() in the process (seen: a
        config file) reuse the number, and the racing read consumed that file's bytes.
        """
        with self._lock:
            devnull = os.open(os.devnull, os.O_RDWR)
            try:
                for fd in (self._master, self._slave):
                    if fd >= 0:
                        os.dup2(devnull, fd)
                        self._tombstones.append(fd)
            finally:
                os.close(devnull)
            self._master = self._slave = -1
            if self._link is not None:
                self._link.unlink(missing_ok=True)

    def __del__(self):
        for fd in getattr(self, "_tombstones", ()):
            try:
                os.close(fd)
            except OSError:
                pass

    def reopen(self) -> None:
        """Close (if open) and create a fresh pty; the link, if any, points to the new slave."""
        self.close()
        with self._lock:
            self._open()


class PtyEmulator:
    """The life cycle an emulator on a `PtyPort` shares: `start()` runs `self._run` (the
    subclass's I/O loop, which returns once `self._stop` is set) in a daemon thread named
    `thread_name`; `stop()` ends it and closes `self.port`; usable as a context manager."""

    thread_name = "pty-emulator"

    def _init_life_cycle(self) -> None:
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self):
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=self.thread_name, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.port.close()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
