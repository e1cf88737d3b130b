import base64
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from borfeo_ros.robot import nikola_protocol as proto


def test_command_round_trip():
    values = list(range(35))
    text = proto.encode_move_all_axes(values)
    assert json.loads(text) == {"Command": "MoveAllAxes", "Vals": ",".join(map(str, values))}
    assert proto.parse_command(text, 35) == values


@pytest.mark.parametrize("text, problem", [
    ("{", "not valid JSON"),
    ("[1, 2]", "expected a JSON object"),
    ('{"Command": "MoveAxis", "Vals": "1"}', "unknown Command"),
    ('{"Command": "MoveAllAxes"}', "without Vals"),
    ('{"Command": "MoveAllAxes", "Vals": "1,2,3"}', "expected 35 values, got 3"),
    ('{"Command": "MoveAllAxes", "Vals": "' + ",".join(["1"] * 34 + ["2.5"]) + '"}', "not a non-negative integer"),
    ('{"Command": "MoveAllAxes", "Vals": "' + ",".join(["1"] * 34 + ["300"]) + '"}', "outside 0..255"),
    ('{"Command": "MoveAllAxes", "Vals": [1, 2]}', "comma-separated string"),
])
def test_bad_commands_are_refused_with_the_reason(text, problem):
    with pytest.raises(proto.ProtocolError, match=problem):
        proto.parse_command(text, 35)


def test_all_feedback_kinds():
    vals = [i * 7 % 256 for i in range(35)]
    assert proto.parse_return(proto.encode_potentio_vals(vals), 35).values == vals
    assert proto.parse_return(proto.encode_potentio_vals_base64(vals), 35).values == vals
    axes = proto.parse_return('{"Message": "PotentioAxes", "Axes": "1,6,32"}', 35)
    assert axes.kind == "PotentioAxes" and axes.axes == [1, 6, 32]
    err = proto.parse_return(proto.encode_error("boom"), 35)
    assert err.kind == "Error" and err.error == "boom"


@pytest.mark.parametrize("text", [
    '{"Message": "PotentioValsBase64", "ValsBase64": "!!!"}',
    '{"Message": "PotentioValsBase64", "ValsBase64": "%s"}' % base64.b64encode(b"\x01\x02").decode(),
    '{"Message": "PotentioAxes", "Axes": "0,99"}',
    '{"Message": "Hello"}',
    '{"Vals": "1,2"}',
])
def test_malformed_feedback_is_a_protocol_error(text):
    with pytest.raises(proto.ProtocolError):
        proto.parse_return(text, 35)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=40),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=12), children, max_size=5),
    max_leaves=20)


@settings(max_examples=400, deadline=None)
@given(st.one_of(
    st.text(max_size=300),
    json_values.map(json.dumps),
    st.fixed_dictionaries({"Message": st.sampled_from(["PotentioVals", "PotentioValsBase64", "PotentioAxes", "Error"])},
                          optional={"Vals": st.text(max_size=200), "ValsBase64": st.text(max_size=80),
                                    "Axes": st.text(max_size=80), "Error": json_values}).map(json.dumps),
))
def test_return_decoder_never_crashes(text):
    try:
        msg = proto.parse_return(text, 35)
    except proto.ProtocolError:
        return
    if msg.values is not None:
        assert len(msg.values) == 35 and all(0 <= v <= 255 for v in msg.values)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300) | json_values.map(json.dumps))
def test_command_parser_never_crashes(text):
    try:
        values = proto.parse_command(text, 35)
    except proto.ProtocolError:
        return
    assert len(values) == 35
