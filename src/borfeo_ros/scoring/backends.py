"""The factory that builds a scoring backend by name (the interface: backend_base)."""

from borfeo_ros.scoring.backend_base import (  # noqa: F401  (re-exported: the package's names)
    Backend,
    BackendUnavailable,
    MissingDependency,
    ModelUnavailable,
)


def _make_minixception(**options):
    from borfeo_ros.scoring.minixception import MiniXceptionBackend
    return MiniXceptionBackend(**options)


def _make_pyfeat(**options):
    from borfeo_ros.scoring.pyfeat_backend import PyFeatBackend
    return PyFeatBackend(**options)


def _check_minixception():
    from borfeo_ros.scoring.minixception_weights import default_weights_path
    default_weights_path()


def _check_pyfeat():
    from borfeo_ros.scoring.pyfeat_backend import check_available, default_cache_dir
    check_available(default_cache_dir(), offline=True)     # the backend's default: no download at run time


_FACTORIES = {
    "minixception": _make_minixception,
    "pyfeat": _make_pyfeat,
}
# What each backend needs, looked for on the file system without loading a model.
_CHECKS = {
    "minixception": _check_minixception,
    "pyfeat": _check_pyfeat,
}
BACKEND_NAMES = tuple(_FACTORIES)
DEFAULT_BACKEND = "minixception"


def _key(name):
    return (name or DEFAULT_BACKEND).strip().lower() if isinstance(name, str) else name


def backend_problem(name: str = DEFAULT_BACKEND) -> str:
    """'' when the backend ``name`` (default options) finds its weights and packages here,
    else what is missing (the message make_backend would raise). Quick: nothing is loaded."""
    key = _key(name)
    if key not in _CHECKS:
        return "unknown scoring backend %r; available: %s" % (name, ", ".join(BACKEND_NAMES))
    try:
        _CHECKS[key]()
    except BackendUnavailable as e:
        return str(e)
    return ""


def make_backend(name: str = DEFAULT_BACKEND, **options) -> Backend:
    """Build the backend called ``name`` ("minixception", the default, or "pyfeat").

    Options go to the backend's constructor (see docs/scorer.md). An unknown
    name raises ValueError listing the known ones; a backend that cannot run
    here raises BackendUnavailable (ModelUnavailable / MissingDependency).
    """
    key = _key(name)
    if key not in _FACTORIES:
        raise ValueError("unknown scoring backend %r; available: %s" % (name, ", ".join(BACKEND_NAMES)))
    return _FACTORIES[key](**options)
