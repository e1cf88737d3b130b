"""Writing files that others in a lab share: atomically, durably, and with the
mode the user's umask gives (tempfile's 0600 would lock a shared folder's
file to one user)."""

import os
import tempfile


def current_umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_shared_file(path, write):
    """Replace `path` with what `write(file)` writes: fsynced, then renamed into place."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix="." + os.path.basename(path) + ".")
    try:
        with os.fdopen(fd, "w") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
