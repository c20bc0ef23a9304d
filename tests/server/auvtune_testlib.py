"""Helpers for the end-to-end tests of `auvtune serve` (standard library only).

- ServerProc: starts `auvtune serve --port 0` on a fresh data directory, parses the port (and the
  token, when bound off loopback) from stdout, stops it with SIGTERM or SIGKILL.
- http_request: one HTTP/1.1 request with full control over Host, Origin, Content-Type, body.
- WSClient: a minimal RFC 6455 client over a raw socket that can also send invalid frames.
"""

import base64
import hashlib
import http.client
import json
import os
import random
import re
import signal
import socket
import struct
import subprocess
import tempfile
import threading
import time

WS_GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
SERVING_RE = re.compile(r"auvtune: serving http://(\S+):(\d+) \(data in (.*)\)")
TOKEN_RE = re.compile(r"auvtune: access token \(also in (.*)\): ([0-9a-f]+)")

# Deterministic masks and handshake keys (the tests use fixed seeds throughout).
_rng = random.Random(20240613)
_rng_lock = threading.Lock()


def _rand_bytes(n):
    with _rng_lock:
        return bytes(_rng.getrandbits(8) for _ in range(n))


# ----------------------------------------------------------------------------------------------
# Server process


class ServerProc:
    """One `auvtune serve` process on its own data directory (created if not given)."""

    def __init__(self, binary, host="127.0.0.1", data_dir=None, args=(), workdir=None):
        self.binary = binary
        self.host = host
        self.own_dir = data_dir is None
        self.data_dir = data_dir or tempfile.mkdtemp(prefix="auvtune-e2e-data-")
        self.args = list(args)
        self.own_workdir = workdir is None
        self.workdir = workdir or tempfile.mkdtemp(prefix="auvtune-e2e-cwd-")
        self.proc = None
        self.port = None
        self.token = None
        self.token_file = None
        self.stdout_lines = []
        self.stderr_path = os.path.join(self.workdir, "stderr.log")
        self._lines_cv = threading.Condition()

    def start(self, timeout=15.0):
        cmd = [self.binary, "serve", "--host", self.host, "--port", "0", "--data", self.data_dir]
        cmd += self.args
        self._stderr = open(self.stderr_path, "ab")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=self._stderr,
                                     cwd=self.workdir, stdin=subprocess.DEVNULL)
        threading.Thread(target=self._pump_stdout, daemon=True).start()
        deadline = time.monotonic() + timeout
        with self._lines_cv:
            while True:
                for line in self.stdout_lines:
                    m = TOKEN_RE.search(line)
                    if m:
                        self.token_file, self.token = m.group(1), m.group(2)
                    m = SERVING_RE.search(line)
                    if m:
                        self.port = int(m.group(2))
                        return self
                if self.proc.poll() is not None:
                    raise RuntimeError("auvtune serve exited with %s: %s" % (
                        self.proc.returncode, self.stderr_text()))
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RuntimeError("auvtune serve printed no 'serving' line in %.0f s" % timeout)
                self._lines_cv.wait(min(left, 0.1))

    def _pump_stdout(self):
        for raw in self.proc.stdout:
            with self._lines_cv:
                self.stdout_lines.append(raw.decode("utf-8", "replace").rstrip("\n"))
                self._lines_cv.notify_all()

    def stderr_text(self):
        try:
            with open(self.stderr_path, "rb") as f:
                return f.read().decode("utf-8", "replace")
        except OSError:
            return ""

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def stop(self, timeout=10.0):
        """SIGTERM, then SIGKILL if it does not exit. Returns the exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._close_pipes()
        return self.proc.returncode

    def remove_dirs(self):
        """Removes the directories this object created (the data directory only if it made it)."""
        import shutil
        if self.own_dir:
            shutil.rmtree(self.data_dir, ignore_errors=True)
        if self.own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def kill9(self):
        if self.proc is not None and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait(10)
        self._close_pipes()

    def _close_pipes(self):
        try:
            self.proc.stdout.close()
        except Exception:
            pass
        try:
            self._stderr.close()
        except Exception:
            pass

    # Convenience -------------------------------------------------------------------------------
    @property
    def hostport(self):
        return "%s:%d" % (self.host, self.port)

    @property
    def origin(self):
        return "http://%s:%d" % (self.host, self.port)

    def request(self, method, path, body=None, **kw):
        if self.token and "token" not in kw:
            kw["token"] = self.token
        if kw.get("token") is False:
            kw["token"] = None
        return http_request(self.host, self.port, method, path, body, **kw)

    def get(self, path, **kw):
        return self.request("GET", path, **kw)

    def put(self, path, body=None, **kw):
        return self.request("PUT", path, body, **kw)

    def post(self, path, body=None, **kw):
        return self.request("POST", path, body, **kw)

    def delete(self, path, **kw):
        return self.request("DELETE", path, **kw)

    def health(self):
        r = self.get("/api/health")
        if r.status != 200:
            raise AssertionError("GET /api/health -> %d %r" % (r.status, r.body[:300]))
        return r.json

    def ws(self, path="/ws", token=True, **kw):
        """A WebSocket client; on a token server the token goes in the query unless token=False."""
        if token is True and self.token:
            path += ("&" if "?" in path else "?") + "token=" + self.token
        return WSClient(self.host, self.port, path, **kw)


# ----------------------------------------------------------------------------------------------
# HTTP


class Response:
    def __init__(self, status, reason, headers, body):
        self.status = status
        self.reason = reason
        self.headers = headers  # http.client.HTTPMessage (case-insensitive get)
        self.body = body
        self._json = None
        self._parsed = False

    @property
    def json(self):
        if not self._parsed:
            self._parsed = True
            try:
                self._json = json.loads(self.body.decode("utf-8"))
            except Exception:
                self._json = None
        return self._json

    def header(self, name):
        return self.headers.get(name)

    def describe(self):
        return "%d %s %s" % (self.status, self.reason, self.body[:400].decode("utf-8", "replace"))


_DEFAULT = object()


def http_request(host, port, method, path, body=None, headers=None, ctype=_DEFAULT,
                 host_header=None, origin=None, token=None, raw_body=None, timeout=15.0):
    """One request on a new connection. body is JSON-encoded unless raw_body (bytes) is given.
    ctype defaults to application/json when there is a body or for PUT/POST; None omits it."""
    conn = http.client.HTTPConnection(host, port, timeout=timeout)
    try:
        conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        conn.putheader("Host", host_header if host_header is not None else "%s:%d" % (host, port))
        data = raw_body
        if data is None and body is not None:
            data = json.dumps(body).encode("utf-8")
        if ctype is _DEFAULT:
            ctype = "application/json" if (data is not None or method in ("PUT", "POST")) else None
        if ctype is not None:
            conn.putheader("Content-Type", ctype)
        if origin is not None:
            conn.putheader("Origin", origin)
        if token is not None:
            conn.putheader("Authorization", "Bearer " + token)
        for k, v in (headers or {}).items():
            conn.putheader(k, v)
        if data is not None or method in ("PUT", "POST", "DELETE"):
            conn.putheader("Content-Length", str(len(data or b"")))
        conn.endheaders(data)
        r = conn.getresponse()
        payload = r.read()
        return Response(r.status, r.reason, r.headers, payload)
    finally:
        conn.close()


def raw_http(host, port, request_bytes, timeout=10.0):
    """Sends bytes as they are and reads the answer until the server closes or one full response
    (by Content-Length) has arrived. Returns (status, headers dict lower-case, body bytes)."""
    s = socket.create_connection((host, port), timeout=timeout)
    try:
        s.sendall(request_bytes)
        buf = b""
        deadline = time.monotonic() + timeout
        while b"\r\n\r\n" not in buf:
            s.settimeout(max(0.01, deadline - time.monotonic()))
            d = s.recv(65536)
            if not d:
                break
            buf += d
        head, _, rest = buf.partition(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        status = int(lines[0].split()[1]) if lines and len(lines[0].split()) > 1 else 0
        hdrs = {}
        for ln in lines[1:]:
            k, _, v = ln.partition(":")
            hdrs[k.strip().lower()] = v.strip()
        n = int(hdrs.get("content-length", "0"))
        while len(rest) < n:
            s.settimeout(max(0.01, deadline - time.monotonic()))
            d = s.recv(65536)
            if not d:
                break
            rest += d
        return status, hdrs, rest[:n] if n else rest
    finally:
        s.close()


# ----------------------------------------------------------------------------------------------
# WebSocket


class HandshakeRefused(Exception):
    def __init__(self, status, headers, body):
        super().__init__("WebSocket handshake refused: %d %r" % (status, body[:200]))
        self.status = status
        self.headers = headers
        self.body = body

    @property
    def json(self):
        try:
            return json.loads(self.body.decode("utf-8"))
        except Exception:
            return None


class WSClosed(Exception):
    def __init__(self, code, reason=b""):
        super().__init__("WebSocket closed by the server with code %r %r" % (code, reason))
        self.code = code
        self.reason = reason


class ConnectionGone(Exception):
    """The TCP connection ended (EOF or reset) without a close frame."""


def xor_mask(data, key):
    n = len(data)
    if n == 0:
        return b""
    k = (key * (n // 4 + 1))[:n]
    return (int.from_bytes(data, "big") ^ int.from_bytes(k, "big")).to_bytes(n, "big")


def build_frame(opcode, payload=b"", fin=True, rsv=0, mask=True, key=None):
    if isinstance(payload, str):
        payload = payload.encode("utf-8")
    b0 = (0x80 if fin else 0) | ((rsv & 7) << 4) | (opcode & 0x0F)
    n = len(payload)
    mbit = 0x80 if mask else 0
    hdr = bytearray([b0])
    if n < 126:
        hdr.append(mbit | n)
    elif n < 65536:
        hdr.append(mbit | 126)
        hdr += struct.pack("!H", n)
    else:
        hdr.append(mbit | 127)
        hdr += struct.pack("!Q", n)
    if mask:
        key = key or _rand_bytes(4)
        hdr += key
        payload = xor_mask(payload, key)
    return bytes(hdr) + payload


class Frame:
    __slots__ = ("fin", "rsv", "opcode", "masked", "payload")

    def __init__(self, fin, rsv, opcode, masked, payload):
        self.fin, self.rsv, self.opcode, self.masked, self.payload = fin, rsv, opcode, masked, payload


class WSClient:
    OP_CONT, OP_TEXT, OP_BIN, OP_CLOSE, OP_PING, OP_PONG = 0, 1, 2, 8, 9, 10

    def __init__(self, host, port, path="/ws", host_header=None, origin=None, headers=None,
                 rcvbuf=None, timeout=10.0, connect=True):
        self.host, self.port, self.path = host, port, path
        self.host_header = host_header or "%s:%d" % (host, port)
        self.origin = origin
        self.extra_headers = headers or {}
        self.rcvbuf = rcvbuf
        self.timeout = timeout
        self.sock = None
        self.buf = bytearray()
        self.response_headers = {}
        self.status = None
        self.unmasked_server_frames = True  # stays True unless a masked server frame appears
        self.close_code = None
        if connect:
            self.connect()

    def connect(self):
        s = socket.socket(socket.AF_INET6 if ":" in self.host else socket.AF_INET, socket.SOCK_STREAM)
        if self.rcvbuf:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.rcvbuf)
        s.settimeout(self.timeout)
        s.connect((self.host, self.port))
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock = s
        key = base64.b64encode(_rand_bytes(16)).decode()
        lines = ["GET %s HTTP/1.1" % self.path, "Host: " + self.host_header, "Upgrade: websocket",
                 "Connection: Upgrade", "Sec-WebSocket-Key: " + key, "Sec-WebSocket-Version: 13"]
        if self.origin is not None:
            lines.append("Origin: " + self.origin)
        for k, v in self.extra_headers.items():
            lines.append("%s: %s" % (k, v))
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode("latin-1"))
        deadline = time.monotonic() + self.timeout
        while b"\r\n\r\n" not in self.buf:
            self._fill(deadline)
        idx = self.buf.index(b"\r\n\r\n")
        head = bytes(self.buf[:idx]).decode("latin-1")
        del self.buf[:idx + 4]
        status_line, *hlines = head.split("\r\n")
        self.status = int(status_line.split()[1])
        for ln in hlines:
            k, _, v = ln.partition(":")
            self.response_headers[k.strip().lower()] = v.strip()
        if self.status != 101:
            n = int(self.response_headers.get("content-length", "0"))
            try:
                while len(self.buf) < n:
                    self._fill(deadline)
            except (ConnectionGone, OSError):
                pass
            body = bytes(self.buf[:n])
            self.close_socket()
            raise HandshakeRefused(self.status, self.response_headers, body)
        expect = base64.b64encode(hashlib.sha1((key + WS_GUID).encode()).digest()).decode()
        if self.response_headers.get("sec-websocket-accept") != expect:
            raise AssertionError("bad Sec-WebSocket-Accept %r (expected %r)" % (
                self.response_headers.get("sec-websocket-accept"), expect))
        return self

    # Low level ---------------------------------------------------------------------------------
    def _fill(self, deadline):
        left = deadline - time.monotonic()
        if left <= 0:
            raise socket.timeout("timed out")
        self.sock.settimeout(left)
        try:
            d = self.sock.recv(262144)
        except (ConnectionResetError, BrokenPipeError) as e:
            raise ConnectionGone(str(e))
        if not d:
            raise ConnectionGone("EOF")
        self.buf += d

    def send_raw(self, data):
        self.sock.sendall(data)

    def send_frame(self, opcode, payload=b"", fin=True, rsv=0, mask=True):
        self.sock.sendall(build_frame(opcode, payload, fin, rsv, mask))

    def send_text(self, text):
        self.send_frame(self.OP_TEXT, text.encode("utf-8") if isinstance(text, str) else text)

    def send_json(self, obj):
        self.send_text(json.dumps(obj))

    def recv_frame(self, timeout=5.0):
        deadline = time.monotonic() + timeout
        while True:
            b = self.buf
            if len(b) >= 2:
                n = b[1] & 0x7F
                off = 2
                if n == 126:
                    if len(b) >= 4:
                        n = struct.unpack_from("!H", b, 2)[0]
                        off = 4
                    else:
                        n = None
                elif n == 127:
                    if len(b) >= 10:
                        n = struct.unpack_from("!Q", b, 2)[0]
                        off = 10
                    else:
                        n = None
                if n is not None:
                    masked = bool(b[1] & 0x80)
                    if masked:
                        off += 4
                    if len(b) >= off + n:
                        payload = bytes(b[off:off + n])
                        if masked:
                            self.unmasked_server_frames = False
                            payload = xor_mask(payload, bytes(b[off - 4:off]))
                        f = Frame(bool(b[0] & 0x80), (b[0] >> 4) & 7, b[0] & 0x0F, masked, payload)
                        del b[:off + n]
                        return f
            self._fill(deadline)

    def recv_message(self, timeout=5.0):
        """(opcode, payload) of the next data message; answers pings; raises WSClosed on a
        close frame (after answering it) and ConnectionGone if the connection drops."""
        deadline = time.monotonic() + timeout
        parts, op = [], None
        while True:
            f = self.recv_frame(max(0.0, deadline - time.monotonic()))
            if f.opcode == self.OP_PING:
                try:
                    self.send_frame(self.OP_PONG, f.payload)
                except OSError:
                    pass
                continue
            if f.opcode == self.OP_PONG:
                continue
            if f.opcode == self.OP_CLOSE:
                code = struct.unpack("!H", f.payload[:2])[0] if len(f.payload) >= 2 else None
                self.close_code = code
                try:
                    self.send_frame(self.OP_CLOSE, f.payload[:2])
                except OSError:
                    pass
                raise WSClosed(code, f.payload[2:])
            if f.opcode in (self.OP_TEXT, self.OP_BIN):
                op = f.opcode
                parts = [f.payload]
            else:
                parts.append(f.payload)
            if f.fin:
                return op, b"".join(parts)

    def recv_json(self, timeout=5.0):
        op, data = self.recv_message(timeout)
        return json.loads(data.decode("utf-8"))

    def recv_until(self, pred, timeout=5.0):
        """Reads JSON messages until pred(msg); returns (msg, messages before it)."""
        deadline = time.monotonic() + timeout
        seen = []
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise socket.timeout("no matching message in %.1f s (saw %d: %s)" % (
                    timeout, len(seen), sorted({m.get("type") + ":" + str(m.get("event", "")) for m in seen})))
            m = self.recv_json(left)
            if pred(m):
                return m, seen
            seen.append(m)

    def expect_close(self, timeout=5.0):
        """Reads until the server's close frame; returns its code (None if the TCP connection
        ended with no close frame)."""
        deadline = time.monotonic() + timeout
        try:
            while True:
                self.recv_message(max(0.0, deadline - time.monotonic()))
        except WSClosed as e:
            return e.code
        except ConnectionGone:
            return None

    def close(self, code=1000):
        try:
            self.send_frame(self.OP_CLOSE, struct.pack("!H", code))
        except OSError:
            pass
        self.close_socket()

    def abort(self):
        """Vanish: RST, no close frame."""
        if self.sock is not None:
            try:
                self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            except OSError:
                pass
        self.close_socket()

    def close_socket(self):
        if self.sock is not None:
            try:
                self.sock.close()
            except OSError:
                pass
            self.sock = None


def hello_of(ws, timeout=5.0):
    m = ws.recv_json(timeout)
    if m.get("type") != "hello":
        raise AssertionError("first message is %r, not hello" % m.get("type"))
    return m


class StreamRecorder(threading.Thread):
    """Reads a WSClient in the background and records state batches (arrival time, seq, t
    column) and every other message."""

    def __init__(self, ws, name="reader", keep_batches=False):
        super().__init__(daemon=True, name=name)
        self.ws = ws
        self.keep_batches = keep_batches
        self.lock = threading.Lock()
        self.batches = []   # (arrival monotonic, seq, t list)
        self.others = []    # (arrival monotonic, msg)
        self.full = []
        self.error = None
        self.close_code = None
        self._halt = threading.Event()

    def run(self):
        try:
            while not self._halt.is_set():
                try:
                    m = self.ws.recv_json(0.2)
                except socket.timeout:
                    continue
                now = time.monotonic()
                with self.lock:
                    if m.get("type") == "state":
                        self.batches.append((now, m["seq"], m["t"]))
                        if self.keep_batches:
                            self.full.append(m)
                    else:
                        self.others.append((now, m))
        except WSClosed as e:
            self.close_code = e.code
        except Exception as e:  # noqa: BLE001 - reported by the test
            if not self._halt.is_set():
                self.error = e

    def stop(self):
        self._halt.set()
        self.join(5)

    def snapshot(self):
        with self.lock:
            return list(self.batches), list(self.others)


def seq_gaps(batches):
    """Number of missing seqs between consecutive recorded batches (0 = none dropped)."""
    gaps = 0
    for a, b in zip(batches, batches[1:]):
        gaps += (b[1] - a[1] - 1)
    return gaps


def t_steps(batches):
    """All consecutive differences of the t column across the recorded batches."""
    ts = [t for _, _, col in batches for t in col]
    return [b - a for a, b in zip(ts, ts[1:])]


def tcp_send_queue(local_port, remote_port):
    """Bytes queued in the kernel for sending on the IPv4 TCP socket local_port -> remote_port
    (from /proc/net/tcp), or None if it cannot be found."""
    try:
        with open("/proc/net/tcp") as f:
            lines = f.read().splitlines()[1:]
    except OSError:
        return None
    for line in lines:
        f = line.split()
        if int(f[1].split(":")[1], 16) == local_port and int(f[2].split(":")[1], 16) == remote_port:
            return int(f[4].split(":")[0], 16)
    return None


def non_loopback_ipv4():
    """A non-loopback IPv4 address of this machine, or None."""
    try:
        out = subprocess.run(["hostname", "-I"], capture_output=True, text=True, timeout=5).stdout
        for a in out.split():
            if re.fullmatch(r"\d+\.\d+\.\d+\.\d+", a) and not a.startswith("127."):
                return a
    except Exception:
        pass
    try:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.connect(("192.0.2.1", 9))  # no packet is sent for UDP connect
        a = s.getsockname()[0]
        s.close()
        if not a.startswith("127.") and a != "0.0.0.0":
            return a
    except OSError:
        pass
    return None


def wait_for(pred, timeout, interval=0.05, what="condition"):
    """pred()'s first truthy value, polled every `interval` s; AssertionError after `timeout` s.
    A guard against a hang, not an assertion on time: tests never depend on how fast."""
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError("gave up after %.0f s waiting for %s" % (timeout, what))
        time.sleep(interval)


def binary_from_argv(argv, script):
    """(the auvtune binary, unittest's argv): the binary is the first argument, or AUVTUNE_BIN.
    Exits 2 with the usage line when neither names an executable."""
    import sys
    args = list(argv)
    if len(args) > 1 and not args[1].startswith("-"):
        binary = args.pop(1)
    else:
        binary = os.environ.get("AUVTUNE_BIN")
    if not binary or not os.access(binary, os.X_OK):
        print("usage: %s PATH/TO/auvtune (or set AUVTUNE_BIN); got %r" % (script, binary), file=sys.stderr)
        sys.exit(2)
    return os.path.abspath(binary), args


class Checks:
    """TAP-like checks for the command-line scripts: `ok - name` or `not ok - name: detail`,
    counted; `exit()` ends the script with 1 when any failed."""

    def __init__(self):
        self.failures = 0

    def __call__(self, name, cond, detail=""):
        print(("ok - " if cond else "not ok - ") + name + ("" if cond else f": {detail}"))
        if not cond:
            self.failures += 1

    def exit(self):
        import sys
        print(f"{self.failures} failed")
        sys.exit(1 if self.failures else 0)
