#!/usr/bin/python3
"""A seeded, bounded fuzz pass over every route of `auvtune serve`'s OpenAPI document (issue 10).

Usage: /usr/bin/python3 tests/server/test_fuzz.py PATH/TO/auvtune [unittest options]
   or: AUVTUNE_BIN=PATH/TO/auvtune /usr/bin/python3 tests/server/test_fuzz.py

Standard library only. The routes, their path parameters, request schemas and documented answers
all come from GET /api/openapi.json of the server under test: nothing here lists the routes.

For every operation (path x method) of the document the fuzz sends requests generated from its
request schema with random.Random(SEED) and a fixed count per route: wrong types per field,
missing required and unknown extra fields, huge, non-finite and negative-zero numbers, numbers as
strings, big arrays and long strings, invalid UTF-8 in strings and keys, truncated and otherwise
broken JSON, non-object top levels, wrong content types, and junk path parameters. Every answer
must carry a status the document lists for that operation (there are no globally documented
answers: the document lists the error statuses per operation), never a 5xx, with a body of the
documented media type; an error is {"error": {"code", "message", "field"}}. A request the
document (and PROTOCOL.md: unknown keys and non-finite numbers are refused) says is invalid must
be refused with a 4xx, and a refused request changes nothing: with the live simulation paused,
GET /api/config, /api/state, /api/experiments, /api/sweeps, /api/tunes, /api/openapi.json and the
simulation part of /api/health must read the same before and after.

Test methods (each on its own server and data directory):
- test_openapi_document_can_drive_the_fuzz: every $ref resolves, path parameters are declared.
- test_invalid_requests_are_refused_and_change_nothing: the main pass; only requests that are
  invalid by construction go to routes that change state; the state is compared after each batch
  (one batch per operation), so that a change is pinned to the route that made it.
- test_absent_and_null_bodies: an empty body where the document requires one, and a JSON `null`
  where it wants an object, on every body-taking route.
- test_plausible_mutations_answer_documented_statuses: mutations that may be valid (-0, 1e308
  where the document gives no range, optional keys left out), not on routes that queue work (202).
- test_deep_nesting_is_malformed: 100,000 nested arrays/objects (200-600 KB), and 65 levels, must
  be 400 "malformed" (over /ws too, within its 64 KiB); 64 levels are still parsed.
- test_duplicate_keys_are_malformed: {"a": 1, "a": 2} as raw text, and a key of the body given
  twice at any level, must be 400 "malformed" (over /ws too).
- test_websocket_fuzz: the same generators as /ws command messages: each gets an error reply, or
  the RFC 6455 close code for invalid UTF-8 (1007) or a message over 64 KiB (1009).

When the server dies, the request that killed it is reported and a new server is started on the
same data directory, so that one crash does not hide the other findings.
"""

import copy
import json
import os
import random
import re
import signal
import sys
import time
import unittest
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import (  # noqa: E402
    binary_from_argv,
    ConnectionGone, ServerProc, WSClosed, build_frame, hello_of, http_request)

BIN = None
SEED = 20240613
TIMINGS = []  # (test name, seconds, requests)

# Counts per route (fixed, so that the run is bounded and repeatable).
INVALID_PER_ROUTE = 60        # random field-level mutations per body-taking operation, main pass
JUNK_PATHS_PER_PARAM = 8      # junk path-parameter values tried per operation
PLAUSIBLE_PER_ROUTE = 12      # test_plausible_mutations...
PLAUSIBLE_ROUTE_BUDGET_S = 2.0
WS_MESSAGES = 48
REQUEST_TIMEOUT_S = 5.0
MAX_BODY_BYTES = 900 * 1024   # under the server's 1 MiB limit
MAX_JSON_DEPTH = 64           # the documented limit (issue 10); deeper is 400 "malformed"

METHODS = ("get", "put", "post", "delete", "patch")
ERROR_KEYS = {"code", "message", "field"}

# Resources created before the fuzz so that {id} parameters also get an existing id: the body
# that creates one, by the collection it is POSTed to. Tiny runs (0.5 s of simulated time).
TINY_SCHEDULE = [{"t": 0, "u": 0.4, "phi_deg": 0, "theta_deg": 5, "psi_deg": 0}]
SEED_BODIES = {
    "/api/experiments": {"scenario": "paper-table4", "controller": "pid", "timeseries_rate_hz": 10,
                         "overrides": {"scenario.duration": 0.5, "scenario.schedule": TINY_SCHEDULE}},
    "/api/sweeps": {"spec": {"name": "fuzz", "scenario": "paper-table4",
                             "set": {"scenario.duration": 0.3, "scenario.schedule": TINY_SCHEDULE}}},
    "/api/tunes": {"spec": {"name": "fuzz", "controller": "pid", "scenarios": ["paper-table4"],
                            "set": {"scenario.duration": 0.3, "scenario.schedule": TINY_SCHEDULE},
                            "parameters": [{"path": "controllers.pid.kp", "min": 10, "max": 100},
                                           {"path": "controllers.pid.kd", "min": 5, "max": 50}],
                            "objective": [{"metric": "run.geodesic_iae_deg_s"}],
                            "optimizer": {"budget": 4}}},
}

# The WebSocket command for each REST command route (PROTOCOL.md, "Commands"); /ws is not in
# the OpenAPI document.
WS_COMMANDS = {
    ("put", "/api/controller"): "set_controller", ("put", "/api/gains/{controller}"): "set_gains",
    ("put", "/api/setpoint"): "set_setpoint", ("put", "/api/schedule"): "set_schedule",
    ("post", "/api/sim/pause"): "pause", ("post", "/api/sim/resume"): "resume",
    ("post", "/api/sim/step"): "step", ("post", "/api/sim/reset"): "reset",
    ("put", "/api/sim/speed"): "set_speed",
}

JUNK_PARAM_VALUES = [
    "nope", "lqr", "PID", "pid%20", "%20pid", "..", "%2e%2e", "..%2f..%2ftoken", "%2fetc%2fpasswd",
    "%00", "pid%00", "%ff%fe", "%C3%A9", "%F0%9F%99%82", "%ED%A0%80", "a" * 300, "1e400", "-0",
    "null", "%5B%5D", "%7B%7D", "%3Cscript%3E", "e000000000000", "s000000000000", "~", "%25",
]
WRONG_CONTENT_TYPES = [None, "text/plain", "application/x-www-form-urlencoded",
                       "multipart/form-data; boundary=x", "application/jsonx", "text/json", "json"]
INVALID_UTF8 = [b"\xff", b"\xfe", b"\xc3\x28", b"\xa0\xa1", b"\xe2\x28\xa1", b"\xe2\x82",
                b"\xf0\x28\x8c\xbc", b"\xf8\xa1\xa1\xa1\xa1", b"\xc0\xaf", b"\xe0\x80\xaf",
                b"\xed\xa0\x80", b"\xed\xbf\xbf", b"\xf4\x90\x80\x80", b"\x80"]
SPECIAL_NUMERALS = ["1e308", "-1e308", "1.7976931348623157e308", "1e400", "-1e400", "1" + "0" * 400,
                    "-0", "-0.0", "0", "5e-324", "1e-400", "18446744073709551616",
                    "9223372036854775808", "-9223372036854775809", "123456789012345678901234567890",
                    "1E5", "1.0", "0.1", "-1", "100000", "100001", "1e5"]
NUMERALS_AS_STRINGS = ["1", "0", "-0", "1.5", "1e308", "1e400", "NaN", "nan", "Infinity", "-Infinity",
                       " 1", "0x10", "1,5", ""]
SYNTAX_JUNK = [
    (b"{", "unterminated object"), (b"}", "lone brace"), (b"[", "unterminated array"),
    (b'{"a"}', "key without value"), (b"{'a': 1}", "single quotes"), (b"{a: 1}", "bare key"),
    (b"[1,]", "trailing comma in array"), (b'{"a": 1,}', "trailing comma in object"),
    (b"NaN", "NaN token"), (b"-Infinity", "Infinity token"), (b'{"a": NaN}', "NaN value"),
    (b"\x00", "NUL byte"), (b"{}\x00", "NUL after document"), (b"{} {}", "two documents"),
    (b"{}x", "garbage after document"), (b"/* c */ {}", "block comment"), (b"// c\n{}", "line comment"),
    (b"nul", "truncated null"), (b"tru", "truncated true"), (b'"\\x41"', "bad escape \\x"),
    (b'"\\u12"', "short \\u escape"), (b'{"a": "\\ud800"}', "lone high surrogate escape"),
    (b'{"a": "\\udfff"}', "lone low surrogate escape"), (b'"unterminated', "unterminated string"),
    (b'{"a": 01}', "leading zero"), (b'{"a": .5}', "leading dot"), (b'{"a": +1}', "plus sign"),
    (b'{"a": 1.}', "trailing dot"), (b'{"a": 1e}', "empty exponent"), (b"\t\n \r", "whitespace only"),
    (b" " * 4096, "4 KiB of spaces"), (b"\xff\xfe{\x00}\x00", "UTF-16 LE with BOM"),
    (b"[" * 10, "ten open brackets"), (b'{"a": "\x01"}', "raw control character in a string"),
    (b'{}\x00{"a": 1}', "a second document after a NUL"), (b"\x00{}", "NUL before the document"),
    (b'{"a\x00b": 1}', "raw NUL in a key"),
    (b'{"\xff": 1}', "invalid UTF-8 key"), (b"\xef\xbb\xbf\xef\xbb\xbf{}", "two byte-order marks"),
]


# ----------------------------------------------------------------------------------------------
# Values that json.dumps cannot write


class Token:
    """Base of the values below: immutable, so copies share them."""
    __slots__ = ()

    def __deepcopy__(self, memo):
        return self


class Raw(Token):
    """A token written as is (numerals such as 1e400 or -0, escapes such as "\\ud800")."""
    __slots__ = ("text",)

    def __init__(self, text):
        self.text = text

    def __repr__(self):
        return self.text


class BadStr(Token):
    """A JSON string whose bytes are not UTF-8."""
    __slots__ = ("data",)

    def __init__(self, data):
        self.data = data

    def __repr__(self):
        return '"%s"' % self.data.decode("latin-1").encode("unicode_escape").decode()


class Dup(Token):
    """An object written from (key, value) pairs, repeats allowed."""
    __slots__ = ("pairs",)

    def __init__(self, pairs):
        self.pairs = pairs


class Nest(Token):
    """depth containers ("array" or "object") around inner, written without recursion."""
    __slots__ = ("depth", "kind", "inner")

    def __init__(self, depth, kind, inner=0):
        self.depth, self.kind, self.inner = depth, kind, inner


def encode(v):
    """The JSON text of v as bytes (UTF-8 for ordinary strings)."""
    out = []
    _encode(v, out)
    return b"".join(out)


def _encode(v, out):
    if v is None:
        out.append(b"null")
    elif v is True:
        out.append(b"true")
    elif v is False:
        out.append(b"false")
    elif isinstance(v, (int, float)):
        out.append(json.dumps(v).encode())
    elif isinstance(v, str):
        out.append(json.dumps(v, ensure_ascii=False).encode("utf-8", "surrogatepass"))
    elif isinstance(v, Raw):
        out.append(v.text.encode("utf-8"))
    elif isinstance(v, BadStr):
        out.append(b'"' + v.data + b'"')
    elif isinstance(v, Nest):
        o, c = (b"[", b"]") if v.kind == "array" else (b'{"a":', b"}")
        out.append(o * v.depth)
        _encode(v.inner, out)
        out.append(c * v.depth)
    elif isinstance(v, (list, tuple)):
        out.append(b"[")
        for i, x in enumerate(v):
            if i:
                out.append(b",")
            _encode(x, out)
        out.append(b"]")
    elif isinstance(v, (dict, Dup)):
        pairs = v.pairs if isinstance(v, Dup) else list(v.items())
        out.append(b"{")
        for i, (k, x) in enumerate(pairs):
            if i:
                out.append(b",")
            _encode(k, out)
            out.append(b":")
            _encode(x, out)
        out.append(b"}")
    else:
        raise TypeError("cannot encode %r" % (v,))


def describe_bytes(data, limit=140):
    if data is None:
        return "(no body)"
    if not data:
        return "(empty body)"
    text = repr(data[:limit])[2:-1]
    return text + ("... (%d bytes)" % len(data) if len(data) > limit else "")


# ----------------------------------------------------------------------------------------------
# The OpenAPI document


class Operation:
    def __init__(self, doc, path, method, item, op):
        self.doc = doc
        self.path = path
        self.method = method
        self.op = op
        params = list(item.get("parameters", [])) + list(op.get("parameters", []))
        self.params = {}
        for p in (resolve(doc, p) for p in params):
            if p.get("in") == "path":
                self.params[p["name"]] = resolve(doc, p.get("schema", {}))
        rb = resolve(doc, op.get("requestBody")) if op.get("requestBody") else None
        self.has_body = rb is not None
        self.body_required = bool(rb and rb.get("required"))
        self.body_schema = None
        if rb:
            media = rb.get("content", {}).get("application/json")
            self.body_schema = resolve(doc, media.get("schema", {})) if media is not None else {}
        # status -> set of documented media types (empty set: no body documented)
        self.responses = {}
        for k, r in op.get("responses", {}).items():
            r = resolve(doc, r)
            self.responses[k] = set((r.get("content") or {}).keys())

    @property
    def key(self):
        return (self.method, self.path)

    def __str__(self):
        return "%s %s" % (self.method.upper(), self.path)

    def documented(self, status):
        """The documented media types for this status, or None if the status is not documented."""
        for k in (str(status), "%dXX" % (status // 100), "%dxx" % (status // 100), "default"):
            if k in self.responses:
                return self.responses[k]
        return None

    def success_statuses(self):
        return {int(k) for k in self.responses if k.isdigit() and 200 <= int(k) < 300}

    def queues_work(self):
        """A POST with a body whose success is 202: it starts runs (experiments, sweeps)."""
        return self.method == "post" and self.has_body and 202 in self.success_statuses()

    def rng(self, salt):
        return random.Random(SEED ^ zlib.crc32(("%s|%s" % (self, salt)).encode()))


def resolve(doc, node, depth=0):
    while isinstance(node, dict) and "$ref" in node:
        ref = node["$ref"]
        if not ref.startswith("#/") or depth > 20:
            raise AssertionError("unresolvable $ref %r" % ref)
        target = doc
        for part in ref[2:].split("/"):
            target = target[part.replace("~1", "/").replace("~0", "~")]
        node = target
        depth += 1
    return node


def operations(doc):
    ops = []
    for path, item in doc.get("paths", {}).items():
        for method in METHODS:
            if method in item:
                ops.append(Operation(doc, path, method, item, item[method]))
    return ops


def all_property_names(doc, node=None, seen=None):
    """Every property name any schema in the document declares (for confusable unknown keys)."""
    names = set() if seen is None else seen
    node = doc if node is None else node
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "properties" and isinstance(v, dict):
                names.update(v.keys())
            all_property_names(doc, v, names)
    elif isinstance(node, list):
        for v in node:
            all_property_names(doc, v, names)
    return names


# ----------------------------------------------------------------------------------------------
# A small validator: does a generated value conform to the document's schema?
#
# Where the document is silent the server's rules from PROTOCOL.md apply: an object schema that
# declares its properties refuses unknown keys (422 "unknown key") and numbers must be finite.
# oneOf is read as anyOf (an empty gains object fits both gain sets). A value that conforms may
# still be refused for a range the document does not give (theta_deg in [-90, 90]): such cases
# are "plausible", never sent where they could change state before the state is compared.

NUMERAL_RE = re.compile(r"-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?")


def raw_number(text):
    if not NUMERAL_RE.fullmatch(text):
        return None
    f = float(text)
    if f in (float("inf"), float("-inf")):
        return None
    if not any(c in text for c in ".eE"):
        return int(text)
    return f


def json_type_ok(v, t):
    if t == "object":
        return isinstance(v, dict)
    if t == "array":
        return isinstance(v, list)
    if t == "string":
        return isinstance(v, str)
    if t == "boolean":
        return isinstance(v, bool)
    if t == "number":
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    if t == "integer":
        return (isinstance(v, int) and not isinstance(v, bool)) or (isinstance(v, float) and v.is_integer())
    if t == "null":
        return v is None
    return True


def same_value(a, b):
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if isinstance(a, str) or isinstance(b, str):
        return isinstance(a, str) and isinstance(b, str) and a == b
    return a == b


def conforms(doc, v, schema, depth=1):
    schema = resolve(doc, schema)
    if not isinstance(schema, dict):
        return True
    if isinstance(v, (BadStr, Dup)):
        return False
    if isinstance(v, Nest):
        return False
    if depth > MAX_JSON_DEPTH:
        return False
    if isinstance(v, Raw):
        if v.text.startswith('"'):
            v = json.loads(v.text)  # a string escape such as "\u0000"
        else:
            v = raw_number(v.text)
            if v is None:
                return False  # not a numeral, or not finite
    for key in ("oneOf", "anyOf"):
        if key in schema and not any(conforms(doc, v, s, depth) for s in schema[key]):
            return False
    for s in schema.get("allOf", []):
        if not conforms(doc, v, s, depth):
            return False
    if "enum" in schema and not any(same_value(v, e) for e in schema["enum"]):
        return False
    if v is None:
        return bool(schema.get("nullable")) or ("type" not in schema and "enum" not in schema)
    t = schema.get("type")
    if t and not json_type_ok(v, t):
        return False
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        if "minimum" in schema and (v < schema["minimum"] or (schema.get("exclusiveMinimum") is True and v == schema["minimum"])):
            return False
        if "maximum" in schema and (v > schema["maximum"] or (schema.get("exclusiveMaximum") is True and v == schema["maximum"])):
            return False
    if isinstance(v, str):
        if len(v) < schema.get("minLength", 0) or len(v) > schema.get("maxLength", 1 << 62):
            return False
        if "pattern" in schema and not re.search(schema["pattern"], v):
            return False
    if isinstance(v, list):
        if len(v) < schema.get("minItems", 0) or len(v) > schema.get("maxItems", 1 << 62):
            return False
        if "items" in schema and not all(conforms(doc, x, schema["items"], depth + 1) for x in v):
            return False
    if isinstance(v, dict):
        props = schema.get("properties", {})
        if any(k not in v for k in schema.get("required", [])):
            return False
        if len(v) > schema.get("maxProperties", 1 << 62) or len(v) < schema.get("minProperties", 0):
            return False
        extra = schema.get("additionalProperties", None if props else True)
        for k, x in v.items():
            if not isinstance(k, str):
                return False
            if k in props:
                if not conforms(doc, x, props[k], depth + 1):
                    return False
            elif extra is False or extra is None:
                return False
            elif isinstance(extra, dict) and not conforms(doc, x, extra, depth + 1):
                return False
    return True


# ----------------------------------------------------------------------------------------------
# Generators


def pattern_sample(pattern):
    """A short string for simple patterns such as ^[0-9]+x[0-9]+$ ("16x16")."""
    p = pattern.strip("^$")
    p = re.sub(r"\[0-9\][+*]|\\d[+*]", "16", p)
    p = re.sub(r"\[a-z\][+*]", "a", p)
    p = re.sub(r"\[A-Za-z0-9_-\][+*]", "a", p)
    return p if re.fullmatch(pattern.strip("^$"), p) else None


def sample(doc, schema, rng=None, depth=0):
    """A plausible value for a schema (not necessarily accepted: ranges are often undocumented)."""
    schema = resolve(doc, schema)
    if not isinstance(schema, dict) or depth > 8:
        return None
    for key in ("oneOf", "anyOf"):
        if key in schema:
            alts = schema[key]
            return sample(doc, alts[rng.randrange(len(alts))] if rng else alts[0], rng, depth)
    if "enum" in schema:
        return schema["enum"][rng.randrange(len(schema["enum"]))] if rng else schema["enum"][0]
    t = schema.get("type")
    if t == "object" or "properties" in schema:
        return {k: sample(doc, s, rng, depth + 1) for k, s in schema.get("properties", {}).items()}
    if t == "array":
        n = max(schema.get("minItems", 1), 1)
        n = min(n, schema.get("maxItems", n))
        return [sample(doc, schema.get("items", {}), rng, depth + 1) for _ in range(n)]
    if t == "string":
        if "pattern" in schema and pattern_sample(schema["pattern"]):
            return pattern_sample(schema["pattern"])
        return schema.get("default", "x")
    if t in ("number", "integer"):
        lo, hi = schema.get("minimum"), schema.get("maximum")
        if lo is not None:
            v = lo
        elif hi is not None:
            v = min(hi, 1)
        else:
            v = 1
        return int(v) if t == "integer" else float(v)
    if t == "boolean":
        return False
    return None


def nodes(doc, value, schema, path=()):
    """(path, value, resolved schema) for the value and everything inside it."""
    schema = resolve(doc, schema) if isinstance(schema, dict) else {}
    for key in ("oneOf", "anyOf"):
        if key in schema:
            alts = [resolve(doc, s) for s in schema[key]]
            fit = [s for s in alts if conforms(doc, value, s)]
            schema = (fit or alts)[0]
    yield path, value, schema
    if isinstance(value, dict):
        props = schema.get("properties", {})
        for k, v in value.items():
            yield from nodes(doc, v, props.get(k, {}), path + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from nodes(doc, v, schema.get("items", {}), path + (i,))


def replaced(root, path, new):
    if not path:
        return new
    root = copy.deepcopy(root)
    cur = root
    for p in path[:-1]:
        cur = cur[p]
    cur[path[-1]] = new
    return root


def removed(root, path):
    root = copy.deepcopy(root)
    cur = root
    for p in path[:-1]:
        cur = cur[p]
    del cur[path[-1]]
    return root


def show_path(path):
    s = ""
    for p in path:
        s += "[%d]" % p if isinstance(p, int) else ("." if s else "") + str(p)
    return s or "(body)"


TYPE_SAMPLES = [("string", "abc"), ("string", ""), ("string", "\u00e9\U0001F642"), ("number", 1.5),
                ("integer", 7), ("number", -3.25), ("boolean", True), ("boolean", False), ("null", None),
                ("array", []), ("array", [1, "a", None]), ("object", {}), ("object", {"k": [1]})]


NOBODY = object()  # a Case that sends no body at all


class Case:
    """One request: a body (a value to encode, or bytes), its content type and what it tests."""

    def __init__(self, label, body=NOBODY, raw=None, ctype="application/json", invalid=None, empty=False):
        self.label = label
        self.body = body
        self.raw = raw
        self.ctype = ctype
        self.invalid = invalid  # True/False when known at construction; None: ask the validator
        self.empty = empty
        self.path_junk = False

    def data(self):
        if self.raw is not None:
            return self.raw
        if self.empty:
            return b""
        if self.body is NOBODY:
            return None
        return encode(self.body)


class Mutator:
    """Mutations of a base body from the operation's request schema, drawn from rng."""

    def __init__(self, doc, op, rng, confusables):
        self.doc, self.op, self.rng = doc, op, rng
        self.schema = op.body_schema or {}
        self.base = base_body(doc, op, rng)
        self.confusables = sorted(confusables)

    def classify(self, case):
        """True if the case is invalid by construction (a 4xx is the only right answer)."""
        if case.path_junk:
            return True
        if self.op.method in ("put", "post") and (
                case.ctype is None or case.ctype.split(";")[0].strip() != "application/json"):
            return True  # PROTOCOL.md: PUT and POST need Content-Type: application/json (415)
        if not self.op.has_body:
            return False  # no body documented: whatever is sent is ignored
        if case.invalid is not None:
            return case.invalid
        if case.empty or case.body is NOBODY:
            return self.op.body_required
        return not conforms(self.doc, case.body, self.schema)

    def pick_node(self, body, want=None):
        ns = [n for n in nodes(self.doc, body, self.schema) if want is None or want(n)]
        return ns[self.rng.randrange(len(ns))] if ns else None

    # Each returns a Case or None (not applicable to this body).
    def wrong_type(self):
        n = self.pick_node(self.base)
        if n is None:
            return None
        path, v, s = n
        # A null body is test_absent_and_null_bodies' case (the server reads it as no body).
        options = [x for t, x in TYPE_SAMPLES if not conforms(self.doc, x, s) and (path or x is not None)]
        if not options:
            return None
        new = options[self.rng.randrange(len(options))]
        return Case("wrong type at %s: %s" % (show_path(path), json.dumps(new, ensure_ascii=False)),
                    replaced(self.base, path, new))

    def number_as_string(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], (int, float)) and not isinstance(n[1], bool))
        if n is None:
            return None
        new = self.rng.choice(NUMERALS_AS_STRINGS)
        return Case("number as a string at %s: %s" % (show_path(n[0]), json.dumps(new)),
                    replaced(self.base, n[0], new))

    def special_number(self):
        n = self.pick_node(self.base, lambda n: n[0] and (self.rng.random() < 0.25 or (
            isinstance(n[1], (int, float)) and not isinstance(n[1], bool))))
        if n is None:
            return None
        tok = self.rng.choice(SPECIAL_NUMERALS)
        return Case("numeral %s at %s" % (tok[:24], show_path(n[0])), replaced(self.base, n[0], Raw(tok)))

    def missing_required(self):
        cands = []
        for path, v, s in nodes(self.doc, self.base, self.schema):
            if isinstance(v, dict):
                cands += [path + (k,) for k in s.get("required", []) if k in v]
        if not cands:
            return None
        p = cands[self.rng.randrange(len(cands))]
        return Case("required %s left out" % show_path(p), removed(self.base, p))

    def left_out(self):
        cands = [n[0] for n in nodes(self.doc, self.base, self.schema) if n[0] and isinstance(n[0][-1], str)]
        if not cands:
            return None
        p = cands[self.rng.randrange(len(cands))]
        return Case("%s left out" % show_path(p), removed(self.base, p))

    def extra_field(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], dict) and "properties" in n[2])
        if n is None:
            return None
        path, v, s = n
        names = [k for k in self.confusables if k not in s.get("properties", {})]
        r = self.rng.random()
        if r < 0.5 and names:
            key = self.rng.choice(names)  # a key another schema of the document declares
        else:
            key = self.rng.choice(["fuzz", "x", "", "__proto__", "constructor", "Type", "id", "type",
                                   "\u0000", "\u00e9", "k" * 1000, " " + next(iter(s["properties"]), "a")])
        value = self.rng.choice([1, "x", None, True, [], {"a": 1}, 1.5])
        body = copy.deepcopy(self.base)
        target = body
        for p in path:
            target = target[p]
        target[key] = value
        return Case("unknown key %s at %s" % (json.dumps(key[:40]), show_path(path)), body)

    def bad_utf8(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], str)) or self.pick_node(self.base)
        if n is None:
            return None
        seq = self.rng.choice(INVALID_UTF8)
        prefix = n[1] if isinstance(n[1], str) else ""
        data = prefix.encode()[: self.rng.randrange(len(prefix) + 1)] + seq + prefix.encode()[:2]
        return Case("invalid UTF-8 %r in a string at %s" % (seq, show_path(n[0])),
                    replaced(self.base, n[0], BadStr(data)), invalid=True)

    def bad_utf8_key(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], dict))
        if n is None:
            return None
        seq = self.rng.choice(INVALID_UTF8)
        keys = list(n[1].keys())
        key = keys[self.rng.randrange(len(keys))] if keys else "a"
        pairs = [(BadStr(k.encode() + seq) if k == key else k, v) for k, v in n[1].items()] or [(BadStr(seq), 1)]
        return Case("invalid UTF-8 %r in key %s at %s" % (seq, key, show_path(n[0])),
                    replaced(self.base, n[0], Dup(pairs)), invalid=True)

    def truncated(self):
        text = encode(self.base)
        if len(text) < 2:
            return None
        for _ in range(5):
            cut = text[: self.rng.randrange(1, len(text))]
            try:
                json.loads(cut.decode("utf-8"))
            except ValueError:
                return Case("truncated after %d of %d bytes" % (len(cut), len(text)), raw=cut, invalid=True)
        return None

    def non_object(self, new=NOBODY):
        if new is NOBODY:
            new = self.rng.choice(self.non_objects())
        return Case("top level %s" % describe_bytes(encode(new), 40), new)

    def non_objects(self):
        return [[], [self.base], "x", 0, True, False, 1.5, "", Raw("1e400"), Raw("-0"), [[{}]]]

    def fixed_cases(self):
        """The same for every body-taking route: each broken text, wrong content type and
        non-object top level once (the random draws add field-level mutations)."""
        out = [Case("not JSON: " + what, raw=raw, invalid=True) for raw, what in SYNTAX_JUNK]
        out += [Case("Content-Type %s" % (ct or "(none)"), self.base, ctype=ct) for ct in WRONG_CONTENT_TYPES]
        out += [self.non_object(v) for v in self.non_objects()]
        return [c for c in out if self.classify(c)]

    def syntax_junk(self):
        raw, what = self.rng.choice(SYNTAX_JUNK)
        return Case("not JSON: " + what, raw=raw, invalid=True)

    def nested(self):
        n = self.pick_node(self.base, lambda n: n[0] != ())
        if n is None:
            return None
        depth = self.rng.randrange(2, 20)
        new = n[1]
        for _ in range(depth):
            new = [new] if self.rng.random() < 0.5 else {"a": new}
        return Case("%s wrapped in %d levels" % (show_path(n[0]), depth), replaced(self.base, n[0], new))

    def big_array(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], list) and n[1])
        if n is None:
            return None
        count = self.rng.choice([4, 7, 1000, 5000])
        return Case("%s repeated to %d items" % (show_path(n[0]), count),
                    replaced(self.base, n[0], (n[1] * count)[:count]))

    def long_string(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], str)) or self.pick_node(self.base, lambda n: n[0] != ())
        if n is None:
            return None
        count = self.rng.choice([300, 5000, 100000])
        ch = self.rng.choice(["a", "\u00e9", "\U0001F642", "\\", '"', "\u0000"])
        return Case("string of %d x %r at %s" % (count, ch, show_path(n[0])), replaced(self.base, n[0], ch * count))

    def wrong_content_type(self):
        ct = self.rng.choice(WRONG_CONTENT_TYPES)
        return Case("Content-Type %s" % (ct or "(none)"), self.base if self.op.has_body else NOBODY, ctype=ct)

    def lone_surrogate(self):
        n = self.pick_node(self.base, lambda n: isinstance(n[1], str))
        if n is None:
            return None
        esc = self.rng.choice(['"\\ud800"', '"\\udfff"', '"pid\\ud83d"', '"\\u0000"'])
        return Case("escape %s at %s" % (esc, show_path(n[0])), replaced(self.base, n[0], Raw(esc)),
                    invalid=(esc != '"\\u0000"') or None)

    def twice(self):
        a = self.generate_one(exclude_raw=True)
        if a is None or a.raw is not None or a.body is NOBODY:
            return None
        saved, self.base = self.base, a.body
        try:
            b = self.generate_one(exclude_raw=True)
        finally:
            self.base = saved
        if b is None or b.raw is not None or b.body is NOBODY:
            return None
        b.label = a.label + "; " + b.label
        b.invalid = True if a.invalid else b.invalid
        return b

    WEIGHTED = [("wrong_type", 6), ("number_as_string", 3), ("special_number", 5), ("missing_required", 2),
                ("left_out", 1), ("extra_field", 5), ("bad_utf8", 3), ("bad_utf8_key", 1), ("truncated", 3),
                ("non_object", 2), ("syntax_junk", 3), ("nested", 2), ("big_array", 1), ("long_string", 2),
                ("wrong_content_type", 2), ("lone_surrogate", 1), ("twice", 2)]
    RAW_KINDS = {"truncated", "syntax_junk", "bad_utf8", "bad_utf8_key", "twice", "wrong_content_type"}

    def generate_one(self, exclude_raw=False):
        kinds = [(k, w) for k, w in self.WEIGHTED if not (exclude_raw and k in self.RAW_KINDS)]
        total = sum(w for _, w in kinds)
        r = self.rng.uniform(0, total)
        for k, w in kinds:
            r -= w
            if r <= 0:
                break
        return getattr(self, k)()

    def cases(self, count, invalid, attempts=40, exclude=()):
        """count cases that are (invalid=True) or are not (False) invalid by construction, none
        the same as one in exclude."""
        out, seen = [], {(c.data(), c.ctype) for c in exclude}
        for _ in range(count * attempts):
            if len(out) >= count:
                break
            c = self.generate_one()
            if c is None or self.classify(c) != invalid:
                continue
            if c.data() is not None and len(c.data()) > MAX_BODY_BYTES:
                continue  # the 1 MiB limit (413) is test_server.py's
            sig = (c.data(), c.ctype)
            if sig in seen:
                continue
            seen.add(sig)
            out.append(c)
        return out


def base_body(doc, op, rng=None):
    """The body the mutations start from: a seed body, or one drawn from the schema (rng picks
    among enum values and oneOf alternatives)."""
    if not op.has_body:
        return None
    for coll, body in SEED_BODIES.items():
        if op.path == coll and conforms(doc, body, op.body_schema):
            return copy.deepcopy(body)
    return sample(doc, op.body_schema, rng)


# ----------------------------------------------------------------------------------------------
# Sending, checking, surviving crashes


class Finding:
    def __init__(self, kind, op, path, case, status, body, detail):
        self.kind, self.op, self.path, self.case = kind, op, path, case
        self.status, self.body, self.detail = status, body, detail

    def repro(self):
        data = self.case.data() if self.case is not None else None
        if self.path == "/ws":
            return "one WebSocket text frame on ws://127.0.0.1:8080/ws after the hello: %s" % (
                describe_bytes(data, 300) if data is not None else "(the whole batch)")
        method = self.op.method.upper() if self.op else "GET"
        head = "curl -sS -i -X %s" % method
        if self.case is not None and self.case.ctype:
            head += " -H 'Content-Type: %s'" % self.case.ctype
        url = "'http://127.0.0.1:8080%s'" % self.path
        if data is None or (not data and method == "GET"):
            return "%s %s" % (head, url)
        if len(data) > 400:
            return "%s --data-binary @body.bin %s   # body.bin: %s" % (head, url, describe_bytes(data, 100))
        lit = "".join(chr(b) if 32 <= b < 127 and chr(b) not in "'\\%" else "\\x%02x" % b for b in data)
        return "printf '%s' | %s --data-binary @- %s" % (lit, head, url)

    def __str__(self):
        if self.case is None:
            return "[%s] %s: %s" % (self.kind, self.path, self.detail)
        return "[%s] %s %s -> %s: %s%s\n      body: %s\n      answer: %s\n      repro: %s" % (
            self.kind, self.op.method.upper() if self.op else "", self.path, self.status,
            self.case.label if self.case else "", (" (" + self.detail + ")") if self.detail else "",
            describe_bytes(self.case.data() if self.case else None, 160),
            describe_bytes(self.body, 240) if isinstance(self.body, bytes) else self.body, self.repro())


class Guard:
    """What a refused request may not change, read while the simulation is paused."""

    def __init__(self, runner, ops):
        self.runner = runner
        self.reads = [op.path for op in ops if op.method == "get" and not op.params
                      and op.path != "/api/health" and "application/json" in (op.documented(200) or ())]
        self.before = None

    def read(self):
        s = self.runner.s
        snap = {}
        for p in self.reads:
            r = s.get(p, timeout=REQUEST_TIMEOUT_S)
            snap[p] = json.loads(r.body) if r.status == 200 else ("status", r.status)
        h = s.get("/api/health", timeout=REQUEST_TIMEOUT_S).json["sim"]
        snap["/api/health sim"] = {k: h.get(k) for k in ("t", "steps", "running", "speed", "fault")}
        return snap

    def capture(self):
        """Pauses the live simulation and waits until two reads 50 ms apart agree."""
        s = self.runner.s
        r = s.post("/api/sim/pause", timeout=REQUEST_TIMEOUT_S)
        if r.status != 200:
            raise AssertionError("POST /api/sim/pause -> %s" % r.describe())
        deadline = time.monotonic() + 3
        prev = self.read()
        while True:
            time.sleep(0.05)
            cur = self.read()
            if cur == prev:
                self.before = cur
                return cur
            if time.monotonic() > deadline:
                raise AssertionError("the paused server's state does not settle: %s" % diff(prev, cur)[:5])
            prev = cur

    def changes(self):
        return diff(self.before, self.read())


def diff(a, b, path=""):
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append("%s.%s: %s -> %s" % (path, k, "absent" if k not in a else json.dumps(a[k])[:80],
                                                 "absent" if k not in b else json.dumps(b[k])[:80]))
            else:
                out += diff(a[k], b[k], "%s.%s" % (path, k) if path else k)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            out += diff(x, y, "%s[%d]" % (path, i))
    elif a != b or type(a) is not type(b):
        out.append("%s: %s -> %s" % (path, json.dumps(a)[:80], json.dumps(b)[:80]))
    return out


class Runner:
    """One server for one test; restarted on the same data directory if it dies."""

    def __init__(self, test):
        self.test = test
        self.first = ServerProc(BIN).start()
        self.s = self.first
        self.servers = [self.first]
        self.findings = []
        self.requests = 0
        self.statuses = {}
        self.crashes = 0
        self.guard = None
        doc = self.s.get("/api/openapi.json")
        test.assertEqual(doc.status, 200, doc.describe())
        self.doc = doc.json
        self.ops = operations(self.doc)
        test.assertTrue(self.ops, "the OpenAPI document lists no operations")
        self.confusables = all_property_names(self.doc)
        self.ids = {}  # collection path -> an existing id

    def close(self):
        for s in self.servers:
            s.stop()
        if not os.environ.get("AUVTUNE_KEEP_DATA"):
            self.first.remove_dirs()
            for s in self.servers[1:]:
                s.remove_dirs()

    # Resources ---------------------------------------------------------------------------------
    def seed_resources(self):
        """Creates one of each resource a {param} route names (a tiny run) and waits for it."""
        for coll, body in SEED_BODIES.items():
            op = next((o for o in self.ops if o.path == coll and o.method == "post"), None)
            if op is None:
                continue
            r = self.s.post(coll, body, timeout=REQUEST_TIMEOUT_S)
            self.test.assertIn(r.status, op.success_statuses(), "seeding %s: %s" % (coll, r.describe()))
            rid = r.json["id"]
            deadline = time.monotonic() + 20
            while True:
                j = self.s.get("%s/%s" % (coll, rid), timeout=REQUEST_TIMEOUT_S).json
                if j and j.get("status") in ("done", "failed", "cancelled", "invalid"):
                    break
                if time.monotonic() > deadline:
                    raise AssertionError("the seeded %s %s did not finish: %r" % (coll, rid, j))
                time.sleep(0.02)
            self.ids[coll] = rid

    def param_values(self, op, name):
        """(plausible values, junk values) for a path parameter."""
        schema = op.params.get(name, {})
        plausible = [v for v in schema.get("enum", []) if isinstance(v, str)]
        prefix = op.path.split("{" + name + "}")[0].rstrip("/")
        if prefix in self.ids:
            plausible.append(self.ids[prefix])
        rng = op.rng("junk:" + name)
        junk = [v for v in JUNK_PARAM_VALUES if v not in plausible]
        if "pattern" in schema:
            # A free-form name (a preset's): the values its pattern admits are not junk.
            junk = [v for v in junk if not re.fullmatch(schema["pattern"].strip("^$"), v)]
        rng.shuffle(junk)
        junk = junk[:JUNK_PATHS_PER_PARAM]
        for v in plausible:
            junk.append(v + "x")
            junk.append(v.upper() if v.upper() != v else v + "%2f")
        return plausible, junk

    def concrete(self, op, values):
        path = op.path
        for k, v in values.items():
            path = path.replace("{%s}" % k, v)
        return path

    # Server lifecycle ----------------------------------------------------------------------------
    def restart(self):
        old = self.s
        old.kill9()
        self.s = ServerProc(BIN, data_dir=self.first.data_dir).start()
        self.servers.append(self.s)
        if self.guard is not None:
            self.guard.capture()

    def check_alive(self, op, path, case, status=None, body=None, wait=False):
        """False (and a crash finding, and a new server) if the server is gone. wait: after a
        connection failed, give a dying process a moment to be seen dead."""
        if wait:
            try:
                self.s.proc.wait(0.5)
            except Exception:  # noqa: BLE001 - subprocess.TimeoutExpired: still running
                pass
        if self.s.alive():
            return True
        rc = self.s.proc.returncode
        what = ("killed by %s" % signal.Signals(-rc).name) if rc is not None and rc < 0 else "exited with %s" % rc
        tail = self.s.stderr_text().strip()[-200:]
        self.crashes += 1
        self.findings.append(Finding("crash", op, path, case, status, body,
                                     "server %s%s" % (what, "; stderr: " + tail if tail else "")))
        self.restart()
        return False

    def health_after_batch(self, op, label):
        try:
            r = self.s.get("/api/health", timeout=REQUEST_TIMEOUT_S)
            if r.status == 200:
                return
            problem = "GET /api/health -> %s" % r.describe()[:200]
        except Exception as e:  # noqa: BLE001 - reported below
            problem = "GET /api/health failed: %r" % e
        if self.check_alive(op, label, None, wait=True):
            self.findings.append(Finding("health", op, label, None, None, None, problem))

    # One request -------------------------------------------------------------------------------
    def send(self, op, path, case, invalid, expect=None):
        """Sends case and checks the answer against the document; invalid: only a 4xx is right.
        expect: (status, code) that must be answered (the deep-nesting and duplicate-key rules)."""
        data = case.data()
        ctype = case.ctype if (data is not None or op.method in ("put", "post")) else None
        self.requests += 1
        try:
            r = http_request(self.s.host, self.s.port, op.method.upper(), path, raw_body=data,
                             ctype=ctype, timeout=REQUEST_TIMEOUT_S)
        except Exception as e:  # noqa: BLE001 - no answer is a finding
            if self.check_alive(op, path, case, wait=True):
                self.findings.append(Finding("no answer", op, path, case, None, None, repr(e)[:200]))
            return None
        self.statuses[r.status] = self.statuses.get(r.status, 0) + 1
        if not self.check_alive(op, path, case, r.status, r.body):
            return r
        problems = self.problems(op, r, invalid)
        if expect is not None:
            st, code = expect
            got = r.json.get("error", {}).get("code") if isinstance(r.json, dict) else None
            if r.status != st or got != code:
                problems.append("expected %d %r" % (st, code))
        if problems:
            self.findings.append(Finding("contract" if expect is None else "limit", op, path, case,
                                         r.status, r.body, "; ".join(problems)))
        return r

    def problems(self, op, r, invalid):
        out = []
        media = op.documented(r.status)
        if r.status >= 500:
            out.append("a 5xx answer")
        if media is None:
            out.append("status %d is not documented for %s (documented: %s)" % (
                r.status, op, ", ".join(sorted(op.responses))))
        if invalid and 200 <= r.status < 300:
            out.append("an invalid request was accepted")
        ct = (r.header("Content-Type") or "").split(";")[0].strip()
        if media and ct not in media:
            out.append("Content-Type %r, documented: %s" % (ct, sorted(media)))
        if r.status >= 400 or (media and "application/json" in media and 200 <= r.status < 300):
            j = r.json
            if j is None:
                out.append("the body is not JSON")
            elif r.status >= 400:
                e = j.get("error") if isinstance(j, dict) else None
                if not (isinstance(j, dict) and set(j) == {"error"} and isinstance(e, dict) and set(e) == ERROR_KEYS
                        and isinstance(e["code"], str) and e["code"] and isinstance(e["message"], str)
                        and e["message"] and (e["field"] is None or isinstance(e["field"], str))):
                    out.append("not an error of the shape {\"error\": {\"code\", \"message\", \"field\"}}")
        return out

    # Reporting ---------------------------------------------------------------------------------
    def report(self, name, t0):
        dt = time.monotonic() - t0
        TIMINGS.append((name, dt, self.requests))
        hist = ", ".join("%s: %d" % kv for kv in sorted(self.statuses.items(), key=lambda kv: str(kv[0])))
        print("  [fuzz] %s: %d requests in %.2f s, %d crash(es); statuses %s" % (
            name, self.requests, dt, self.crashes, hist), flush=True)

    def fail_on_findings(self, what, details=30):
        """One line per finding, then the details (body, answer, a curl line) of the first ones."""
        if not self.findings:
            return
        summary = []
        for f in self.findings:
            route = ("%s %s" % (f.op.method.upper(), f.path)) if f.op is not None and f.case is not None else f.path
            summary.append("%-14s %-48s %-5s %s" % (
                f.kind, route[:48], f.status if f.status is not None else "-",
                (f.case.label + ": " if f.case else "") + f.detail)[:260])
        shown = [str(f) for f in self.findings[:details]]
        self.test.fail("%s: %d finding(s)\n  %s\n\n  details%s:\n  %s" % (
            what, len(self.findings), "\n  ".join(summary),
            " of the first %d" % details if len(self.findings) > details else "", "\n  ".join(shown)))



# ----------------------------------------------------------------------------------------------
# Tests


class FuzzTestCase(unittest.TestCase):
    maxDiff = None

    def setUp(self):
        self.t0 = time.monotonic()
        self.run_ = Runner(self)
        self.addCleanup(self.run_.close)

    def plausible_combinations(self, op):
        """Every combination of the plausible values of the path parameters ([{}] if none)."""
        combos = [{}]
        for name in op.params:
            plausible, junk = self.run_.param_values(op, name)
            combos = [dict(c, **{name: v}) for c in combos for v in (plausible or junk[:1])]
        return combos

    def plausible_values(self, op):
        """{name: first plausible value} (or junk, when a parameter has none)."""
        out = {}
        for name in op.params:
            plausible, junk = self.run_.param_values(op, name)
            out[name] = plausible[0] if plausible else junk[0]
        return out

    def guard_batch(self, op, label):
        """Health, then the state comparison; a change is attributed to this batch and re-read."""
        run = self.run_
        run.health_after_batch(op, label)
        changes = run.guard.changes()
        if changes:
            run.findings.append(Finding("state changed", op, label, None, None, None,
                                        "after this batch: " + "; ".join(changes[:8])))
            run.guard.capture()


class OpenApiTests(FuzzTestCase):
    def test_openapi_document_can_drive_the_fuzz(self):
        run = self.run_
        doc = run.doc
        self.assertTrue(str(doc.get("openapi", "")).startswith("3."), doc.get("openapi"))
        bodies = 0
        for op in run.ops:
            with self.subTest(op=str(op)):
                self.assertTrue(op.responses, "no responses documented")
                for name in re.findall(r"\{([^}]+)\}", op.path):
                    self.assertIn(name, op.params, "path parameter {%s} is not declared" % name)
                if op.has_body:
                    bodies += 1
                    self.assertIsInstance(op.body_schema, dict, "no application/json request schema")
                    self.assertTrue(conforms(doc, base_body(doc, op), op.body_schema),
                                    "the generated base body does not fit the schema: %r" % base_body(doc, op))
                for k in op.responses:
                    self.assertTrue(k.isdigit() or k in ("default",) or re.fullmatch(r"[1-5]XX", k), k)
        self.assertGreater(bodies, 0)
        print("  [fuzz] the document lists %d operations on %d paths, %d with a request body" % (
            len(run.ops), len(doc["paths"]), bodies), flush=True)
        run.report("openapi", self.t0)


class RouteFuzzTests(FuzzTestCase):
    def test_invalid_requests_are_refused_and_change_nothing(self):
        run = self.run_
        run.seed_resources()
        run.guard = Guard(run, run.ops)
        run.guard.capture()
        for op in run.ops:
            rng = op.rng("main")
            mut = Mutator(run.doc, op, rng, run.confusables)
            values = self.plausible_values(op)
            path = run.concrete(op, values)
            if op.has_body:
                # Body mutations on each plausible path (now and then with a query string); a
                # base body of its own for each, so that enum values and oneOf alternatives vary.
                combos = self.plausible_combinations(op)
                for values_i in combos:
                    m = Mutator(run.doc, op, op.rng("main:%s" % sorted(values_i.items())), run.confusables)
                    path_i = run.concrete(op, values_i)
                    fixed = m.fixed_cases()
                    for c in fixed + m.cases(max(12, INVALID_PER_ROUTE // len(combos)), invalid=True, exclude=fixed):
                        q = "?fuzz=%d" % rng.randrange(100) if rng.random() < 0.05 else ""
                        run.send(op, path_i + q, c, True)
                    # A body key named like a path parameter is an unknown key like any other:
                    # refused, neither shadowing the path nor silently dropped.
                    if isinstance(m.base, dict):
                        for name in op.params:
                            plausible, junk = run.param_values(op, name)
                            others = [v for v in plausible if v != values_i[name]][:1]
                            for v in others + [junk[0], 5, None]:
                                c = Case("unknown key %s (a path parameter's name) = %s" % (name, json.dumps(v)),
                                         dict(m.base, **{name: v}))
                                if m.classify(c):
                                    run.send(op, path_i, c, True)
            elif op.method == "get":
                # Safe to send as they are: plain, with a junk query, with a body GET ignores.
                run.send(op, path, Case("plain GET", ctype=None), False)
                run.send(op, path + "?x=1&%ff=%00", Case("junk query", ctype=None), False)
                run.send(op, path, Case("GET with a broken JSON body", raw=b'{"a":'), False)
            else:
                # No request body documented (a DELETE, a POST .../cancel): a body must not
                # matter; on a PUT or POST a wrong content type is still refused.
                junk = {n: run.param_values(op, n)[1][0] for n in op.params}
                c = Case("a broken JSON body where none is documented", raw=b'{"a": [1, 2')
                c.path_junk = bool(junk)
                run.send(op, run.concrete(op, junk), c, mut.classify(c))
                if op.method in ("put", "post"):
                    c = mut.wrong_content_type()
                    run.send(op, path, c, mut.classify(c))
            # Junk path parameters (with the base body, which alone might be valid).
            for name in op.params:
                plausible, junk = run.param_values(op, name)
                for v in junk:
                    c = Case("junk {%s} = %s" % (name, v[:40]), mut.base if op.has_body else NOBODY,
                             ctype="application/json" if op.method in ("put", "post") else None)
                    c.path_junk = True
                    run.send(op, run.concrete(op, dict(values, **{name: v})), c, True)
                if op.method == "get":
                    for v in plausible[1:]:
                        run.send(op, run.concrete(op, dict(values, **{name: v})),
                                 Case("{%s} = %s" % (name, v), ctype=None), False)
            self.guard_batch(op, str(op))
        run.report("invalid requests", self.t0)
        run.fail_on_findings("invalid requests over %d operations" % len(run.ops))

    def test_absent_and_null_bodies(self):
        """No body where one is required, and `null` where an object is wanted, on every
        body-taking route; refused and without effect, or (body optional) a documented answer."""
        run = self.run_
        run.guard = Guard(run, run.ops)
        run.guard.capture()
        for op in run.ops:
            if not op.has_body or op.method == "get":
                continue
            mut = Mutator(run.doc, op, op.rng("absent"), run.confusables)
            path = run.concrete(op, self.plausible_values(op))
            cases = [Case("no body (Content-Length: 0)", empty=True), Case("JSON null", None),
                     Case("JSON null with spaces", raw=b"  null \n", invalid=True)]
            for c in cases:
                if not mut.classify(c):
                    continue  # an optional body left out: valid (and it may change state)
                run.send(op, path, c, True)
            self.guard_batch(op, str(op))
        run.report("absent and null bodies", self.t0)
        run.fail_on_findings("absent and null bodies")

    def test_plausible_mutations_answer_documented_statuses(self):
        """Mutations that may be valid (-0, 1e308 where no range is documented, keys left out):
        any documented answer, never a 5xx. Not sent to routes that queue runs (202)."""
        run = self.run_
        run.seed_resources()
        deletes = []
        for op in run.ops:
            if op.method == "get":
                continue
            values = self.plausible_values(op)
            path = run.concrete(op, values)
            if op.method == "delete":
                deletes.append((op, path))
                continue
            if op.queues_work():
                continue
            mut = Mutator(run.doc, op, op.rng("plausible"), run.confusables)
            t_route = time.monotonic()
            cases = ([Case("the base body", mut.base)] if op.has_body else [Case("no body", empty=True)])
            cases += mut.cases(PLAUSIBLE_PER_ROUTE, invalid=False) if op.has_body else []
            for c in cases:
                if time.monotonic() - t_route > PLAUSIBLE_ROUTE_BUDGET_S:
                    break
                run.send(op, path, c, mut.classify(c))
            run.health_after_batch(op, str(op))
            run.s.post("/api/sim/pause", timeout=REQUEST_TIMEOUT_S)  # keep the cores for the test
        for op, path in deletes:
            run.send(op, path, Case("existing id", ctype=None), False)
            run.send(op, path, Case("the same id again", ctype=None), False)
            run.health_after_batch(op, str(op))
        run.report("plausible mutations", self.t0)
        run.fail_on_findings("plausible mutations")


class ParserLimitTests(FuzzTestCase):
    """Documents the parser must refuse as 400 "malformed" before anything else looks at them."""

    def body_ops(self):
        return [op for op in self.run_.ops if op.has_body and op.method != "get"]

    def test_deep_nesting_is_malformed(self):
        run = self.run_
        run.guard = Guard(run, run.ops)
        run.guard.capture()
        for op in self.body_ops():
            mut = Mutator(run.doc, op, op.rng("deep"), run.confusables)
            path = run.concrete(op, self.plausible_values(op))
            base = mut.base if isinstance(mut.base, dict) else {}
            field = next(iter(base), "fuzz")  # a key of the body (an unknown one if it has none)
            cases = [
                Case("100,000 nested arrays at the top (200 KB)", Nest(100000, "array")),
                Case("100,000 nested objects at the top (600 KB)", Nest(100000, "object")),
                Case("%d nested arrays (one past the limit)" % (MAX_JSON_DEPTH + 1), Nest(MAX_JSON_DEPTH + 1, "array")),
            ]
            cases += [
                Case("100,000 nested arrays in %s" % field, dict(base, **{field: Nest(100000, "array")})),
                Case("%d levels: %s holds %d nested arrays" % (MAX_JSON_DEPTH + 1, field, MAX_JSON_DEPTH),
                     dict(base, **{field: Nest(MAX_JSON_DEPTH, "array")})),
            ]
            for c in cases:
                run.send(op, path, c, True, expect=(400, "malformed"))
            # At the limit: parsed, then refused for its value (a wrong type or an unknown key).
            c = Case("%d levels: %s holds %d nested arrays (at the limit)" % (MAX_JSON_DEPTH, field, MAX_JSON_DEPTH - 1),
                     dict(base, **{field: Nest(MAX_JSON_DEPTH - 1, "array")}))
            r = run.send(op, path, c, True)
            if r is not None and r.status == 400 and isinstance(r.json, dict) and \
                    r.json.get("error", {}).get("code") == "malformed":
                run.findings.append(Finding("limit", op, path, c, r.status, r.body,
                                            "%d levels must still be parsed" % MAX_JSON_DEPTH))
            self.guard_batch(op, str(op))
        # The same over /ws (messages up to 64 KiB: 20,000 levels fit).
        probe = WsProbe(run)
        deep = MAX_JSON_DEPTH + 1
        for label, msg, code in [
                ("ping with 20,000 nested arrays in x (40 KB)", Dup([("type", "ping"), ("id", "d1"), ("x", Nest(20000, "array"))]), "malformed"),
                ("set_setpoint with 20,000 nested arrays in theta_deg", Dup([("type", "set_setpoint"), ("id", "d2"), ("theta_deg", Nest(20000, "array"))]), "malformed"),
                ("30,000 nested arrays (60 KB)", Nest(30000, "array"), "malformed"),
                ("10,000 nested objects (60 KB)", Nest(10000, "object"), "malformed"),
                ("ping, %d levels" % deep, Dup([("type", "ping"), ("id", "d3"), ("x", Nest(deep - 1, "array"))]), "malformed"),
                ("ping, %d levels (at the limit)" % (deep - 1), Dup([("type", "ping"), ("id", "d4"), ("x", Nest(deep - 2, "array"))]), "invalid")]:
            probe.send(label, encode(msg), error_code=code)
        probe.finish()
        self.guard_batch(None, "/ws")
        run.report("deep nesting", self.t0)
        run.fail_on_findings("deep nesting (the limit is %d levels)" % MAX_JSON_DEPTH)

    def test_duplicate_keys_are_malformed(self):
        run = self.run_
        run.guard = Guard(run, run.ops)
        run.guard.capture()
        for op in self.body_ops():
            mut = Mutator(run.doc, op, op.rng("dup"), run.confusables)
            path = run.concrete(op, self.plausible_values(op))
            cases = [Case('{"a": 1, "a": 2}', raw=b'{"a": 1, "a": 2}'),
                     Case('{"a": 1, "a": 1}', raw=b'{"a": 1, "a": 1}')]
            for p, v, s in nodes(run.doc, mut.base, op.body_schema):
                if not isinstance(v, dict) or not v:
                    continue
                k = next(iter(v))
                other = sample(run.doc, s.get("properties", {}).get(k, {}), op.rng("dup:" + show_path(p)))
                for label, second in (("another value", other if other != v[k] else "zz"), ("the same value", v[k])):
                    pairs = list(v.items()) + [(k, second)]
                    cases.append(Case("key %s twice at %s, %s" % (k, show_path(p), label), replaced(mut.base, p, Dup(pairs))))
                if len(cases) >= 8:
                    break
            for c in cases:
                run.send(op, path, c, True, expect=(400, "malformed"))
            self.guard_batch(op, str(op))
        probe = WsProbe(run)
        for label, raw in [
                ("type twice", b'{"type": "ping", "type": "ping", "id": "k1"}'),
                ("id twice", b'{"type": "ping", "id": "k2", "id": "k3"}'),
                ("controller twice", b'{"type": "set_controller", "id": "k4", "controller": "pid", "controller": "adaptive"}'),
                ("speed twice", b'{"type": "set_speed", "id": "k5", "speed": 1, "speed": 2}'),
                ("steps twice", b'{"type": "step", "id": "k6", "steps": 1, "steps": 1}'),
                ("a nested key twice", b'{"type": "set_gains", "id": "k7", "controller": "pid", "gains": {"kp": [1, 1, 1], "kp": [2, 2, 2]}}')]:
            probe.send(label, raw, error_code="malformed")
        probe.finish()
        self.guard_batch(None, "/ws")
        run.report("duplicate keys", self.t0)
        run.fail_on_findings("duplicate keys")


class WsProbe:
    """One /ws client that sends text messages and checks each answer (reconnects on a close)."""
    OP = type("WsOp", (), {"method": "ws"})()

    def __init__(self, run):
        self.run = run
        self.ws = None
        self.sent = 0
        self.connect()

    def connect(self):
        self.ws = self.run.s.ws(timeout=REQUEST_TIMEOUT_S)
        hello_of(self.ws)

    def send(self, label, text, error_code=None):
        """An error reply must come back (with error_code, if given); text that is not UTF-8 must
        be closed with 1007 and a message over 64 KiB with 1009 (RFC 6455, PROTOCOL.md)."""
        run = self.run
        expect_close = None
        try:
            text.decode("utf-8")
        except UnicodeDecodeError:
            expect_close = 1007
        if len(text) > 64 * 1024:
            expect_close = 1009
        self.sent += 1
        run.requests += 1
        problem = None
        try:
            self.ws.send_raw(build_frame(1, text))
            m, _ = self.ws.recv_until(lambda m: m.get("type") in ("ack", "error"), timeout=3)
            e = m.get("error")
            if expect_close:
                problem = "answered %s instead of closing with %d" % (m.get("type"), expect_close)
            elif m["type"] != "error":
                problem = "acknowledged: %s" % json.dumps(m)[:200]
            elif not (isinstance(e, dict) and set(e) == ERROR_KEYS and isinstance(e["code"], str)
                      and isinstance(e["message"], str) and (e["field"] is None or isinstance(e["field"], str))):
                problem = "not an error of the documented shape: %s" % json.dumps(m)[:200]
            elif not (isinstance(m.get("status"), int) and 400 <= m["status"] < 500):
                problem = "error status %r is not a 4xx" % m.get("status")
            elif error_code is not None and e["code"] != error_code:
                problem = "error %s %r, expected %r: %s" % (m["status"], e["code"], error_code, e["message"][:120])
            if m["type"] == "error":
                k = "ws %s" % m.get("status")
                run.statuses[k] = run.statuses.get(k, 0) + 1
        except WSClosed as e:
            k = "ws close %s" % e.code
            run.statuses[k] = run.statuses.get(k, 0) + 1
            if e.code != expect_close:
                problem = "closed with %s (expected %s)" % (e.code, expect_close or "an error reply")
            self.ws.close_socket()
            self.ws = None
        except (ConnectionGone, OSError) as e:  # socket.timeout is an OSError
            problem = "no answer: %r" % e
            self.ws.close_socket()
            self.ws = None
        case = Case(label, raw=text)
        if problem:
            run.findings.append(Finding("websocket", self.OP, "/ws", case, None, None, problem))
        alive = run.check_alive(self.OP, "/ws", case, wait=problem is not None and self.ws is None)
        if not alive or self.ws is None:
            if self.ws is not None:
                self.ws.close_socket()
            self.connect()

    def finish(self):
        """The connection still serves: a ping gets its ack."""
        self.ws.send_json({"type": "ping", "id": "last"})
        m, _ = self.ws.recv_until(lambda m: m.get("type") in ("ack", "error"), timeout=3)
        self.ws.close()
        return m


def ws_text(op, body_pairs, i, params):
    """The /ws message for a REST command body: type, id (and controller) first."""
    keys = {k for k, _ in body_pairs}
    head = [(k, v) for k, v in (("type", WS_COMMANDS[op.key]), ("id", "f%d" % i)) if k not in keys]
    if op.params and "controller" not in keys:
        head.append(("controller", params.get("controller", "pid")))
    return encode(Dup(head + list(body_pairs)))


class WebSocketFuzzTests(FuzzTestCase):
    def test_websocket_fuzz(self):
        run = self.run_
        run.guard = Guard(run, run.ops)
        run.guard.capture()
        rng = random.Random(SEED ^ 0x5753)
        by_key = {op.key: op for op in run.ops}
        command_ops = [by_key[k] for k in WS_COMMANDS if k in by_key]
        self.assertTrue(command_ops, "no command route of PROTOCOL.md is in the OpenAPI document")
        messages = []  # (label, text)
        for i in range(WS_MESSAGES):
            op = command_ops[i % len(command_ops)]
            mut = Mutator(run.doc, op, op.rng("ws:%d" % i), run.confusables)
            c = None
            for _ in range(30):
                c = mut.generate_one()
                if c is not None and c.ctype == "application/json" and mut.classify(c):
                    break
                c = None
            if c is None:
                continue
            if c.raw is not None:
                text = c.raw
            elif isinstance(c.body, dict):
                text = ws_text(op, c.body.items(), i, self.plausible_values(op))
            elif isinstance(c.body, Dup):
                text = ws_text(op, c.body.pairs, i, self.plausible_values(op))
            else:
                text = encode(c.body)
            messages.append(("%s: %s" % (WS_COMMANDS[op.key], c.label), text))
        messages += [
            ("no type", b'{"id": "n1"}'), ("type is a number", b'{"type": 5, "id": "n2"}'),
            ("unknown type", b'{"type": "explode", "id": "n3"}'), ("ping with a key", b'{"type": "ping", "id": "n4", "x": 1}'),
            ("stream 1e400", b'{"type": "stream", "id": "n5", "rate_hz": 1e400}'),
            ("stream as a string", b'{"type": "stream", "id": "n6", "rate_hz": "50"}'),
            ("top-level array", b'[{"type": "ping"}]'), ("empty text", b""),
            ("invalid UTF-8 in a string", b'{"type": "ping", "id": "\xff"}'),
            ("NUL after the message", b'{"type": "ping", "id": "n8"}\x00'),
            ("a second document after a NUL", b'{"type": "ping", "id": "n9"}\x00{"type": "explode"}'),
            ("trailing comma", b'{"type": "ping", "id": "n10",}'),
            ("comment", b'/* c */ {"type": "ping", "id": "n11"}'),
            ("NaN", b'{"type": "stream", "id": "n12", "rate_hz": NaN}'), ("single quotes", b"{'type': 'ping'}"),
            ("100,000 nested arrays (200 KB, over 64 KiB)", encode(Nest(100000, "array"))),
        ]
        rng.shuffle(messages)
        probe = WsProbe(run)
        for label, text in messages:
            probe.send(label, text)
        m = probe.finish()
        self.assertEqual((m["type"], m["id"]), ("ack", "last"), m)
        run.health_after_batch(None, "/ws")
        changes = run.guard.changes()
        if changes:
            run.findings.append(Finding("state changed", None, "/ws", None, None, None, "; ".join(changes[:8])))
        run.report("websocket (%d messages)" % probe.sent, self.t0)
        run.fail_on_findings("WebSocket messages")


# ----------------------------------------------------------------------------------------------


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_fuzz.py")
    t0 = time.monotonic()
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    total = time.monotonic() - t0
    print("\n==== fuzz (seed %d): %.1f s wall ====" % (SEED, total))
    for name, dt, n in TIMINGS:
        print("  %-40s %6.2f s  %5d requests" % (name, dt, n))
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
