#!/usr/bin/python3
"""The Foxglove endpoint's answers to malformed client messages (issue 15; PROTOCOL.md "Foxglove
WebSocket"): bad JSON, an unknown op, wrong types, a huge message, a subscription to a channel
that does not exist, bad binary frames, bad service calls. Each is answered with a status (or a
serviceCallFailure for a call), and the connection and the server go on: the same client then
subscribes and gets data. Past the hard limit (1 MiB) the server closes with 1009 and stays up.

Usage: /usr/bin/python3 tests/server/test_foxglove_ws.py PATH/TO/auvtune [unittest options]
Standard library only (the raw WebSocket client of auvtune_testlib, which can send what a
well-behaved client never would); tests/foxglove_ws/ drives the endpoint with Foxglove's client.
"""

import json
import os
import struct
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import (HandshakeRefused, ServerProc, WSClient, binary_from_argv, build_frame,  # noqa: E402
                             http_request, tcp_send_queue)

BIN = None
SUBPROTOCOL = {"Sec-WebSocket-Protocol": "foxglove.websocket.v1"}


def service_call(service, call, payload, encoding=b"json"):
    return struct.pack("<BIII", 2, service, call, len(encoding)) + encoding + payload


class FoxgloveMalformedTests(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = ServerProc(BIN).start()

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()

    def connect(self):
        ws = WSClient("127.0.0.1", self.server.port, path="/foxglove", headers=SUBPROTOCOL)
        self.assertEqual(ws.response_headers.get("sec-websocket-protocol"), "foxglove.websocket.v1")
        greeting = [ws.recv_json() for _ in range(3)]
        self.assertEqual([m["op"] for m in greeting], ["serverInfo", "advertise", "advertiseServices"])
        op, frame = ws.recv_message()  # the time frame
        self.assertEqual((op, frame[0], len(frame)), (WSClient.OP_BIN, 2, 9))
        return ws, greeting

    def next_text(self, ws, timeout=5.0):
        """The next JSON message, skipping the binary frames (time, data)."""
        while True:
            op, data = ws.recv_message(timeout)
            if op == WSClient.OP_TEXT:
                return json.loads(data.decode())

    def assert_status(self, ws, *words):
        m = self.next_text(ws)
        self.assertEqual(m["op"], "status", m)
        self.assertEqual(m["level"], 2, m)
        for w in words:
            self.assertIn(w, m["message"])
        return m

    def assert_alive(self, ws, channels):
        """The same connection still works: a subscription to /auv/state brings a data frame."""
        state = next(c["id"] for c in channels if c["topic"] == "/auv/state")
        ws.send_json({"op": "subscribe", "subscriptions": [{"id": 77, "channelId": state}]})
        while True:
            op, data = ws.recv_message()
            if op == WSClient.OP_BIN and data[0] == 1:
                sub, t_ns = struct.unpack_from("<IQ", data, 1)
                self.assertEqual(sub, 77)
                msg = json.loads(data[13:].decode())
                self.assertEqual(t_ns, round(msg["t"] * 1e9))
                return

    def test_malformed_text_messages_are_answered_with_a_status(self):
        ws, greeting = self.connect()
        cases = [
            ("{not json", ["not JSON"]),
            ("[1, 2, 3]", ["op"]),
            (json.dumps({"op": 5}), ["op"]),
            (json.dumps({"op": "launchMissiles"}), ["launchMissiles", "valid"]),
            (json.dumps({"op": "subscribe"}), ["subscriptions"]),
            (json.dumps({"op": "subscribe", "subscriptions": "all"}), ["subscriptions"]),
            (json.dumps({"op": "subscribe", "subscriptions": [{"id": "a", "channelId": 1}]}), ["id"]),
            (json.dumps({"op": "subscribe", "subscriptions": [{"id": -1, "channelId": 1}]}), ["u32"]),
            (json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 99}]}), ["99", "not advertised"]),
            (json.dumps({"op": "unsubscribe", "subscriptionIds": [12345]}), ["12345"]),
            (json.dumps({"op": "getParameters", "parameterNames": "controllers.pid.kp"}), ["parameterNames"]),
            (json.dumps({"op": "advertise", "channels": []}), ["clientPublish"]),
        ]
        for text, words in cases:
            with self.subTest(text=text):
                ws.send_text(text)
                self.assert_status(ws, *words)
        # setParameters with a bad element: a status, then the answer with the current values.
        ws.send_json({"op": "setParameters", "parameters": [{"value": 3}], "id": "x"})
        self.assert_status(ws, "name")
        answer = self.next_text(ws)
        self.assertEqual((answer["op"], answer["id"]), ("parameterValues", "x"))
        ws.send_json({"op": "setParameters", "parameters": [{"name": "controllers.pid.kp", "value": "fast"}], "id": "y"})
        self.assert_status(ws, "controllers.pid.kp")
        answer = self.next_text(ws)
        self.assertEqual(answer["id"], "y")
        self.assertEqual(answer["parameters"][0]["value"], [60, 60, 45])
        # Subscribing to the same channel twice, or reusing an id.
        ws.send_json({"op": "subscribe", "subscriptions": [{"id": 5, "channelId": 8}]})
        ws.send_json({"op": "subscribe", "subscriptions": [{"id": 6, "channelId": 8}]})
        self.assert_status(ws, "already subscribed")
        ws.send_json({"op": "subscribe", "subscriptions": [{"id": 5, "channelId": 7}]})
        self.assert_status(ws, "in use")
        self.assert_alive(ws, greeting[1]["channels"])
        ws.close()

    def test_bad_binary_frames_and_service_calls(self):
        ws, greeting = self.connect()
        ws.send_frame(WSClient.OP_BIN, b"")
        self.assert_status(ws, "empty")
        ws.send_frame(WSClient.OP_BIN, b"\x01\x00\x00\x00\x00{}")
        self.assert_status(ws, "clientPublish")
        ws.send_frame(WSClient.OP_BIN, b"\x09abc")
        self.assert_status(ws, "opcode 9")
        ws.send_frame(WSClient.OP_BIN, b"\x02\x01\x00")
        self.assert_status(ws, "too short")
        ws.send_frame(WSClient.OP_BIN, struct.pack("<BIII", 2, 1, 1, 1000) + b"json")
        self.assert_status(ws, "encoding length")
        for frame, words in [
            (service_call(42, 1, b"{}"), ["42", "not advertised"]),
            (service_call(1, 2, b"{}", encoding=b"cbor"), ["cbor", "json"]),
            (service_call(1, 3, b"{oops"), ["not JSON"]),
            (service_call(1, 4, b"[1]"), ["object"]),
            (service_call(3, 5, json.dumps({"steps": 2}).encode()), ["pause first"]),
            (service_call(1, 6, json.dumps({"bogus": 1}).encode()), ["bogus"]),
        ]:
            with self.subTest(frame=frame):
                ws.send_frame(WSClient.OP_BIN, frame)
                m = self.next_text(ws)
                self.assertEqual(m["op"], "serviceCallFailure", m)
                self.assertEqual(m["callId"], struct.unpack_from("<I", frame, 5)[0])
                for w in words:
                    self.assertIn(w, m["message"])
        # A good call is answered with a Service Call Response (opcode 3) carrying its ids; then a
        # step with a bad count fails naming it, and nothing ran.
        ws.send_frame(WSClient.OP_BIN, service_call(1, 7, b""))
        while True:
            op, data = ws.recv_message()
            if op == WSClient.OP_BIN and data[0] == 3:
                break
        service, call, n = struct.unpack_from("<III", data, 1)
        self.assertEqual((service, call, data[13:13 + n]), (1, 7, b"json"))
        paused = json.loads(data[13 + n:].decode())
        self.assertTrue(paused["ok"])
        ws.send_frame(WSClient.OP_BIN, service_call(3, 8, json.dumps({"steps": "many"}).encode()))
        m = self.next_text(ws)
        self.assertEqual((m["op"], m["callId"]), ("serviceCallFailure", 8))
        self.assertIn("steps", m["message"])
        self.assertIn("valid", m["message"])
        state = http_request("127.0.0.1", self.server.port, "GET", "/api/state").json
        self.assertEqual(state["status"]["t"], paused["t"])
        ws.send_frame(WSClient.OP_BIN, service_call(2, 9, b"{}"))
        self.assert_alive(ws, greeting[1]["channels"])
        ws.close()

    def test_huge_messages(self):
        ws, greeting = self.connect()
        # Over the 64 KiB message limit: refused with a status, the connection stays.
        ws.send_text(json.dumps({"op": "getParameters", "parameterNames": ["x" * 100000]}))
        self.assert_status(ws, "too large", "65536")
        self.assert_alive(ws, greeting[1]["channels"])
        # Past 1 MiB the server closes with 1009 (message too big) and goes on serving. It judges
        # by the frame header's length, so the test sends the header and the first 4 KiB only: a
        # client writing all 1.2 MB would meet a broken pipe once the server has closed (seen in
        # CI), and the close frame would go unread.
        frame = build_frame(WSClient.OP_TEXT, ("[" + "0," * 600000 + "0]").encode(), True, 0, True)
        ws.send_raw(frame[:4096])
        self.assertEqual(ws.expect_close(10.0), 1009)
        ws.close_socket()
        ws2, _ = self.connect()
        ws2.close()
        self.assertEqual(http_request("127.0.0.1", self.server.port, "GET", "/api/health").status, 200)

    def test_upgrade_refusals(self):
        with self.assertRaises(HandshakeRefused) as e:
            WSClient("127.0.0.1", self.server.port, path="/foxglove")
        self.assertEqual(e.exception.status, 400)
        self.assertIn(b"foxglove.websocket.v1", e.exception.body)
        with self.assertRaises(HandshakeRefused) as e:
            WSClient("127.0.0.1", self.server.port, path="/foxglove", headers=SUBPROTOCOL,
                     origin="http://evil.example")
        self.assertEqual(e.exception.status, 403)
        with self.assertRaises(HandshakeRefused) as e:
            WSClient("127.0.0.1", self.server.port, path="/foxglove", headers=SUBPROTOCOL,
                     host_header="evil.example")
        self.assertEqual(e.exception.status, 400)


class FoxgloveRateFlagTests(unittest.TestCase):
    def test_bad_rates_are_usage_errors_naming_the_topic_or_the_range(self):
        for spec, words in [("/auv/nope=5", ["/auv/nope", "/auv/state", "/tf"]),
                            ("/auv/events=5", ["/auv/events", "valid"]),
                            ("/auv/state=0", ["0.1 to 1000"]),
                            ("/auv/state=fast", ["fast", "0.1 to 1000"]),
                            ("state", ["TOPIC=HZ"])]:
            with self.subTest(spec=spec):
                r = subprocess.run([BIN, "serve", "--port", "0", "--foxglove-rate", spec],
                                   capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL)
                self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
                for w in words:
                    self.assertIn(w, r.stderr)


class FoxgloveStalledClientTests(unittest.TestCase):
    """A Foxglove client that stops reading loses its own oldest data frames (and is told how
    many), while another client gets every message and the simulation keeps its deadlines."""

    RATED = ["/auv/state", "/auv/setpoint", "/tf", "/auv/theta_hat"]

    def test_a_stalled_client_drops_its_frames_and_nobody_else_notices(self):
        # Every sample on four channels (about 2 MB/s) fills the stalled client's buffers soon.
        args = ["--scenario", "paper-table4"]
        for t in self.RATED:
            args += ["--foxglove-rate", t + "=1000"]
        srv = ServerProc(BIN, args=args).start()
        try:
            self.assertEqual(srv.put("/api/controller", {"controller": "adaptive"}).status, 200)
            stalled = WSClient("127.0.0.1", srv.port, path="/foxglove", headers=SUBPROTOCOL, rcvbuf=4096)
            channels = None
            while channels is None:  # the greeting, then it stops reading
                op, data = stalled.recv_message()
                if op == WSClient.OP_TEXT and json.loads(data)["op"] == "advertise":
                    channels = {c["topic"]: c["id"] for c in json.loads(data)["channels"]}
            stalled.send_json({"op": "subscribe", "subscriptions": [
                {"id": i, "channelId": channels[t]} for i, t in enumerate(self.RATED)]})
            reader = WSClient("127.0.0.1", srv.port, path="/foxglove", headers=SUBPROTOCOL)
            reader.send_json({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": channels["/auv/state"]}]})
            stamps, stop, errors = [], threading.Event(), []

            def read():
                try:
                    while not stop.is_set():
                        op, data = reader.recv_message(timeout=5.0)
                        if op == WSClient.OP_BIN and data[0] == 1:
                            stamps.append(struct.unpack_from("<Q", data, 5)[0])
                except Exception as e:  # noqa: BLE001 - reported below
                    errors.append(e)

            t = threading.Thread(target=read)
            t.start()
            h0 = srv.health()
            # Until the kernel's send queue towards the stalled client stops growing (it is full),
            # then 1 s more: past that the server's own queue for it (512 frames) overflows.
            start, last_q = time.monotonic(), None
            while time.monotonic() - start < 20.0:
                q = tcp_send_queue(srv.port, stalled.sock.getsockname()[1])
                if q is not None and q > 0 and q == last_q and time.monotonic() - start > 2.0:
                    break
                last_q = q
                time.sleep(0.25)
            time.sleep(1.0)
            h1 = srv.health()
            stop.set()
            t.join()
            self.assertEqual(errors, [])
            # The reading client has every sample: consecutive timestamps 1 ms apart.
            steps = {b - a for a, b in zip(stamps, stamps[1:])}
            self.assertEqual(steps, {1000000}, sorted(steps)[:5])
            self.assertGreater(len(stamps), 2000)
            # The simulation thread is not held up by a client (a miss or two from the OS, as in
            # test_server's stalled /ws client, is allowed on a loaded machine).
            self.assertLessEqual(h1["sim"]["missed_deadlines"] - h0["sim"]["missed_deadlines"], 2)
            # The stalled client, reading again, is told that it lost frames.
            warned = None
            deadline = time.monotonic() + 20.0
            while warned is None and time.monotonic() < deadline:
                op, data = stalled.recv_message(timeout=10.0)
                if op == WSClient.OP_TEXT:
                    m = json.loads(data)
                    if m["op"] == "status" and "dropped" in m["message"]:
                        warned = m
            self.assertIsNotNone(warned)
            self.assertEqual(warned["level"], 1)
            reader.close()
            stalled.close()
        finally:
            srv.stop()


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_foxglove_ws.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
