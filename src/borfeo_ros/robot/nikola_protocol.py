"""Nikola's controller protocol: JSON strings on `rc/command` and `rc/return`.

Command:  {"Command": "MoveAllAxes", "Vals": "v1,...,vN"}
Feedback: {"Message": "PotentioVals", "Vals": "p1,...,pN"}
          {"Message": "PotentioValsBase64", "ValsBase64": "<base64 of N bytes>"}
          {"Message": "PotentioAxes", "Axes": "a1,...,ak"}
          {"Message": "Error", "Error": "<text>"}   (sent by borfeo's stub)
Parsers are strict and raise ProtocolError, never anything else.
"""

import base64
import binascii
import json
from dataclasses import dataclass
from typing import List, Optional

MOVE_ALL_AXES = "MoveAllAxes"


class ProtocolError(ValueError):
    """A message that does not follow the controller protocol."""


@dataclass(frozen=True)
class ReturnMessage:
    """One parsed message from `rc/return`: its kind and what that kind carries."""
    kind: str                           # PotentioVals | PotentioValsBase64 | PotentioAxes | Error
    values: Optional[List[int]] = None  # potentiometer readings (both Potentio* kinds)
    axes: Optional[List[int]] = None    # PotentioAxes
    error: Optional[str] = None         # Error


def encode_move_all_axes(values):
    """The MoveAllAxes command for one value per axis."""
    return json.dumps({"Command": MOVE_ALL_AXES, "Vals": ",".join(str(int(v)) for v in values)})


def encode_potentio_vals(values):
    """A PotentioVals message (the readings as text), as the controller sends it."""
    return json.dumps({"Message": "PotentioVals", "Vals": ",".join(str(int(v)) for v in values)})


def encode_potentio_vals_base64(values):
    """A PotentioValsBase64 message (one byte per reading), as the controller sends it."""
    return json.dumps({"Message": "PotentioValsBase64",
                       "ValsBase64": base64.b64encode(bytes(int(v) for v in values)).decode("ascii")})


def encode_error(text):
    """An Error message, as borfeo's stub sends it."""
    return json.dumps({"Message": "Error", "Error": str(text)})


def _object(text):
    if not isinstance(text, str):
        raise ProtocolError("expected a JSON string, got %s" % type(text).__name__)
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as e:
        raise ProtocolError("not valid JSON: %s" % e) from None
    if not isinstance(data, dict):
        raise ProtocolError("expected a JSON object, got %s" % type(data).__name__)
    return data


def _int_list(field, text, n=None, lo=0, hi=255):
    if not isinstance(text, str):
        raise ProtocolError("%s: expected a comma-separated string, got %s" % (field, type(text).__name__))
    parts = [p.strip() for p in text.split(",")] if text.strip() else []
    if n is not None and len(parts) != n:
        raise ProtocolError("%s: expected %d values, got %d" % (field, n, len(parts)))
    out = []
    for i, p in enumerate(parts):
        if not p.isdigit() or not p.isascii():
            raise ProtocolError("%s: value %d (%r) is not a non-negative integer" % (field, i + 1, p[:20]))
        v = int(p)
        if not lo <= v <= hi:
            raise ProtocolError("%s: value %d (%d) is outside %d..%d" % (field, i + 1, v, lo, hi))
        out.append(v)
    return out


def parse_command(text, n_axes):
    """The N values of a MoveAllAxes command; ProtocolError for anything else."""
    data = _object(text)
    command = data.get("Command")
    if command != MOVE_ALL_AXES:
        raise ProtocolError("unknown Command %r (only %s is supported)" % (command, MOVE_ALL_AXES))
    if "Vals" not in data:
        raise ProtocolError("MoveAllAxes without Vals")
    return _int_list("Vals", data["Vals"], n_axes)


def parse_return(text, n_axes):
    """A feedback message from the controller; ProtocolError when malformed."""
    data = _object(text)
    kind = data.get("Message")
    if kind == "PotentioVals":
        return ReturnMessage(kind, values=_int_list("Vals", data.get("Vals"), n_axes))
    if kind == "PotentioValsBase64":
        raw = data.get("ValsBase64")
        if not isinstance(raw, str):
            raise ProtocolError("ValsBase64: expected a base64 string")
        try:
            decoded = base64.b64decode(raw.encode("ascii"), validate=True)
        except (binascii.Error, UnicodeEncodeError, ValueError) as e:
            raise ProtocolError("ValsBase64: not valid base64: %s" % e) from None
        if len(decoded) != n_axes:
            raise ProtocolError("ValsBase64: expected %d bytes, got %d" % (n_axes, len(decoded)))
        return ReturnMessage(kind, values=list(decoded))
    if kind == "PotentioAxes":
        return ReturnMessage(kind, axes=_int_list("Axes", data.get("Axes"), None, 1, n_axes))
    if kind == "Error":
        return ReturnMessage(kind, error=str(data.get("Error", ""))[:1000])
    raise ProtocolError("unknown Message %r" % (kind,))
