"""Writing files that others in a lab share: atomically, durably, and with the
mode the user's umask gives (tempfile's 0600 would lock a shared folder's
file to one user)."""

import os
import tempfile


def current_umask():
    """The process's umask (read by setting one and putting it back)."""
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


def folder_problem(path):
    """'' when `path` is a folder this user can write in, or can be made one; else what stands in the way.

    Nothing is created: a launch checks its runs root before anything starts."""
    path = os.path.abspath(os.path.expanduser(path))
    probe = path
    while not os.path.lexists(probe):
        probe = os.path.dirname(probe)
    if not os.path.exists(probe):
        return "%s is a broken link" % probe
    if not os.path.isdir(probe):
        return "%s is a file, not a folder" % probe if probe == path else \
            "%s is a file, so no folder can be made under it" % probe
    if not os.access(probe, os.W_OK | os.X_OK):
        return "%s is not writable by this user" % probe
    return ""
