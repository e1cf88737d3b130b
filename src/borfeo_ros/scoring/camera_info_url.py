"""Where a camera's calibration file is: camera_info_manager's URL rules.

usb_cam and the other ROS camera drivers take `~camera_info_url` and read it
with camera_info_manager; these are its rules, so the same URL works here:

- ``file:///abs/path/name.yaml``: a file (an absolute path);
- ``package://pkg/rel/path.yaml``: a file inside a ROS package;
- ``${NAME}`` is replaced by the camera name and ``${ROS_HOME}`` by ROS's home
  (``~/.ros`` unless $ROS_HOME says otherwise), before the scheme is read;
- an empty URL: no calibration. (camera_info_manager then looks for
  ``${ROS_HOME}/camera_info/${NAME}.yaml``; borfeo's camera_node instead keeps
  its fixed pinhole model, because scoring faces needs no calibration.)

A plain absolute path is accepted too. Anything else is an error that says
what was expected. The package lookup and ROS home are passed in, so this
module stays free of ROS.
"""

import os
import re

SCHEMES = ("file://", "package://")
_VARIABLE = re.compile(r"\$\{([^}]*)\}")


class CameraInfoUrlError(ValueError):
    """A camera_info_url that names no readable calibration file."""


def substitute(url, camera_name, ros_home):
    """``${NAME}`` and ``${ROS_HOME}`` replaced; any other ``${...}`` is an error."""
    values = {"NAME": camera_name, "ROS_HOME": ros_home}

    def replace(match):
        name = match.group(1)
        if name not in values:
            raise CameraInfoUrlError("camera_info_url %r: unknown variable ${%s} (known: ${NAME}, ${ROS_HOME})"
                                     % (url, name))
        return values[name]

    return _VARIABLE.sub(replace, url)


def resolve_camera_info_url(url, camera_name, package_path, ros_home):
    """The calibration file's path for ``url``, or None for an empty URL.

    ``package_path(name)`` returns a ROS package's directory (raising
    KeyError, LookupError or OSError when it is unknown); ``ros_home`` is
    the directory ``${ROS_HOME}`` stands for. The file must exist.
    """
    url = (url or "").strip()
    if not url:
        return None
    expanded = substitute(url, camera_name, ros_home)
    if expanded.startswith("file://"):
        path = expanded[len("file://"):]
        if not os.path.isabs(path):
            raise CameraInfoUrlError("camera_info_url %r: file:// takes an absolute path (file:///home/...)" % url)
    elif expanded.startswith("package://"):
        package, _, rest = expanded[len("package://"):].partition("/")
        if not package or not rest:
            raise CameraInfoUrlError("camera_info_url %r: expected package://<package>/<path in it>" % url)
        try:
            root = package_path(package)
        except (KeyError, LookupError, OSError) as e:
            raise CameraInfoUrlError("camera_info_url %r: ROS package %r not found (%s)" % (url, package, e))
        path = os.path.join(root, rest)
    elif os.path.isabs(expanded):
        path = expanded
    else:
        raise CameraInfoUrlError("camera_info_url %r: expected file:///abs/path.yaml, package://pkg/path.yaml "
                                 "or an absolute path" % url)
    if not os.path.isfile(path):
        raise CameraInfoUrlError("camera_info_url %r: no calibration file at %s" % (url, path))
    return path
