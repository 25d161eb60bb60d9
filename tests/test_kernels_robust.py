"""check() and load() never crash on damaged kernel files: they return problems or raise InputError."""
from __future__ import annotations

import copy
import json

from hypothesis import HealthCheck, given, settings, strategies as st

from labreduce import kernels as K
from labreduce.core.errors import InputError

BASE = K.thesis_kernels().to_dict()

junk = st.recursive(st.none() | st.booleans() | st.integers(-10, 10) | st.floats(allow_nan=True)
                    | st.text(max_size=6) | st.sampled_from(["m/s", "kg", "um", "furlong^", "1/s", "(", "degC"]),
                    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c, max_size=3),
                    max_leaves=6)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


PATHS = [p for p in _paths(BASE) if p]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), junk, st.booleans()), min_size=1, max_size=4))
def test_damaged_documents_give_problems_not_crashes(edits):
    doc = copy.deepcopy(BASE)
    for path, value, delete in edits:
        node = doc
        try:
            for k in path[:-1]:
                node = node[k]
            if delete and isinstance(node, dict):
                node.pop(path[-1], None)
            else:
                node[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue
    problems = K.check(doc)
    assert all(isinstance(p, K.Problem) and p.field for p in problems)
    try:
        ks = K.from_dict(doc)
    except InputError as e:
        assert e.field  # every refusal names a field
        assert [p for p in problems if p.level == "error"]
    else:
        assert not [p for p in problems if p.level == "error"]
        json.dumps(ks.to_dict())  # what loads can be written again
        for k in ks:
            assert all(isinstance(v, float) for v in k.params_si.values())
