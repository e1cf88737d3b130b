"""The expression library: named poses, from the robot's expression file and
from the optimized bests that runs save.

Names: `neutral`, single action units (`AU12`), `prototype_<emotion>` and
`prototype_<emotion>_open`, optimized `borfeo_<emotion>` (best) and
`borfeo_<emotion>_<k>` (the k-th of the dissimilar top set). A bare emotion
name resolves to the optimized best when one is saved, else the prototype.
Every pose is checked against the safety rules when it is loaded.
"""

import datetime
import os

import yaml

from ..emotions import EMOTIONS
from ..files import write_shared_file
from .safety import describe, validate


class ExpressionError(ValueError):
    """An expression file is malformed or a pose breaks the safety rules."""


def _pose(robot, changes, key):
    values = list(robot.neutral)
    if not isinstance(changes, dict):
        raise ExpressionError("%s: expected a mapping axis id -> value" % key)
    for axis_id, v in changes.items():
        if not isinstance(axis_id, int) or not 1 <= axis_id <= robot.n_axes:
            raise ExpressionError("%s: unknown axis %r (axes are 1..%d)" % (key, axis_id, robot.n_axes))
        values[axis_id - 1] = v
    return values


def _checked(robot, values, key):
    problems = validate(robot, values)
    if problems:
        raise ExpressionError("%s: unsafe pose: %s" % (key, describe(problems)))
    return [int(v) for v in values]


def load_expression_file(robot, path):
    """Named poses from an expression file (prototypes, open variants, single AUs)."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as e:
        raise ExpressionError("expression file %s: %s" % (path, e)) from None
    if data.get("robot") not in (None, robot.name):
        raise ExpressionError("expression file %s is for robot %r, not %r" % (path, data["robot"], robot.name))
    poses = {}
    mouth_open = data.get("mouth_open") or {}
    extra = data.get("open_variant_extra") or {}
    for emotion, changes in (data.get("prototypes") or {}).items():
        if emotion not in EMOTIONS:
            raise ExpressionError("%s: prototypes.%s: not one of %s" % (path, emotion, ", ".join(EMOTIONS)))
        key = "%s: prototypes.%s" % (path, emotion)
        if emotion == "neutral":
            poses["neutral"] = _checked(robot, _pose(robot, changes, key), key)
            continue
        poses["prototype_" + emotion] = _checked(robot, _pose(robot, changes, key), key)
        if mouth_open:
            merged = dict(changes)
            merged.update(mouth_open)
            merged.update(extra.get(emotion) or {})
            poses["prototype_%s_open" % emotion] = _checked(robot, _pose(robot, merged, key), key + " (open)")
    for name, changes in (data.get("single_au") or {}).items():
        key = "%s: single_au.%s" % (path, name)
        poses[str(name)] = _checked(robot, _pose(robot, changes, key), key)
    poses.setdefault("neutral", list(robot.neutral))
    return poses


class ExpressionLibrary:
    """Poses by name; optimized bests live in a YAML file that runs append to."""

    def __init__(self, robot, expression_file=None, saved_file=None):
        self.robot = robot
        self.expression_file = expression_file
        self.saved_file = saved_file
        self._static = load_expression_file(robot, expression_file) if expression_file else {
            "neutral": list(robot.neutral)}
        self._saved = {}
        self.reload()

    def reload(self):
        """Re-read the saved bests (another process may have added some)."""
        self._saved = {}
        if not self.saved_file or not os.path.exists(self.saved_file):
            return
        try:
            with open(self.saved_file) as f:
                data = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError) as e:
            raise ExpressionError("saved expressions %s: %s" % (self.saved_file, e)) from None
        for name, entry in (data.get("expressions") or {}).items():
            key = "%s: %s" % (self.saved_file, name)
            if not isinstance(entry, dict) or "values" not in entry:
                raise ExpressionError("%s: expected a mapping with 'values'" % key)
            self._saved[str(name)] = _checked(self.robot, entry["values"], key)

    def names(self):
        """Every name the library resolves, sorted: static poses, saved bests and the emotions that stand for one."""
        aliases = [e for e in EMOTIONS if e != "neutral" and self._resolve(e) is not None]
        return sorted(set(self._static) | set(self._saved) | set(aliases))

    def resolve(self, name):
        """(entry, source) of the pose `name` stands for, or None: source "saved"
        (an optimized best in saved_file) or "robot" (the robot's named poses,
        expression_file). A bare emotion stands for its saved best, else its prototype."""
        candidates = [name] + (["borfeo_" + name, "prototype_" + name] if name in EMOTIONS else [])
        for entry in candidates:
            if entry in self._saved:
                return entry, "saved"
            if entry in self._static:
                return entry, "robot"
        return None

    def describe_resolution(self, name):
        """'<entry>: <where it is kept>' of the pose `name` stands for; KeyError (listing the names) when none."""
        found = self.resolve(name)
        if found is None:
            self.get(name)          # raises the KeyError that lists the known names
        entry, source = found
        if source == "saved":
            e = self.entry(entry) or {}
            return "%s: a saved best in %s, from run %s (trial %s)" % (entry, self.saved_file, e.get("run_dir", "?"),
                                                                       e.get("trial", "?"))
        if self.expression_file:
            return "%s: the robot's named poses in %s" % (entry, self.expression_file)
        return "%s: the robot file's neutral pose (%s)" % (entry, self.robot.source)

    def _resolve(self, name):
        found = self.resolve(name)
        if found is None:
            return None
        entry, source = found
        return (self._saved if source == "saved" else self._static)[entry]

    def get(self, name):
        """The 35 values of a named pose; KeyError lists the known names."""
        values = self._resolve(name)
        if values is None:
            raise KeyError("unknown expression %r; known: %s" % (name, ", ".join(self.names())))
        return list(values)

    def entry(self, name):
        """The saved entry of an optimized pose (values and what made it), or None."""
        return (self._read().get("expressions") or {}).get(name)

    def entries(self):
        """{name: entry} of the saved expressions."""
        return dict(self._read().get("expressions") or {})

    def history(self):
        """Entries a later save replaced, oldest first."""
        return list(self._read().get("replaced") or [])

    def _read(self):
        if not self.saved_file or not os.path.exists(self.saved_file):
            return {"robot": self.robot.name, "expressions": {}}
        with open(self.saved_file) as f:
            return yaml.safe_load(f) or {"robot": self.robot.name, "expressions": {}}

    def save(self, name, values, **info):
        """Add or replace one optimized pose."""
        self.save_group({name: (values, info)})

    def save_group(self, poses, remove=(), replaced_by=""):
        """Add or replace several poses in one atomic write (a run's best and its
        runners-up go in together), dropping the names in `remove`. Whatever is
        replaced or dropped is kept in the file's `replaced` list."""
        checked = {name: _checked(self.robot, values, "expression %s" % name) for name, (values, _) in poses.items()}
        data = self._read()
        expressions = data.setdefault("expressions", {})
        now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        history = data.setdefault("replaced", [])
        for name in list(poses) + [n for n in remove if n not in poses]:
            if name in expressions:
                history.append({"name": name, "entry": expressions.pop(name), "replaced": now,
                                "by": replaced_by})
        del history[:-HISTORY_KEPT]
        for name, (_, info) in poses.items():
            entry = {"values": checked[name], "saved": now}
            entry.update(info)
            expressions[name] = entry
        write_shared_file(self.saved_file, lambda f: yaml.safe_dump(data, f, sort_keys=True, default_flow_style=None))
        for name in remove:
            self._saved.pop(name, None)
        self._saved.update(checked)

    def restore(self, name):
        """Put back the most recent entry that replaced `name` was replaced by; returns it."""
        data = self._read()
        history = data.get("replaced") or []
        for k in range(len(history) - 1, -1, -1):
            if history[k]["name"] == name:
                old = history[k]["entry"]
                _checked(self.robot, old["values"], "expression %s" % name)
                break
        else:
            raise KeyError("no replaced entry of %r to restore" % name)
        self.save_group({name: (old["values"], {k: v for k, v in old.items() if k not in ("values", "saved")})},
                        replaced_by="restore")
        return old


HISTORY_KEPT = 100   # replaced entries the file keeps
