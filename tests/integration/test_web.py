#!/usr/bin/env python3
"""susp web in a real browser: the real suspd (realtime, 1 kHz publishing), the real susp web,
and Debian's chromium, headless, driven over the DevTools protocol (standard library only: the
protocol's websocket is a few lines of framing). Every wait polls a condition with a deadline.

Checks: the page is served, the stream reaches the page's plots (its frame count and step grow
over time), the frame rate, the frames' envelopes (a one-sample outlier in them, no step range
skipped, every sample counted), the views and controls (the heave picture's three series,
plots that fill, pause, zoom, the window, the choice of signals, the CSV export, the fleet
rows, controls above 900 px, a click's acknowledgement with its step and its event), a fault injected with `susp inject` shows on the page, a command
from the page is refused read-only and acknowledged with --allow-commands (the same checks
as susp inject), and bad --port / --bind values are errors that name what was wrong.

The page's defence (docs/web.md): an attacker's attempts, over raw HTTP and from pages of
another site in the same browser (chromium maps the attacker's name evil.example to this
machine, which is what DNS rebinding achieves), are counted and must all be refused, and the
daemon's count of accepted commands must not move; the real page, clicked, still commands the
vehicle with its token. A non-loopback --bind needs --allow-remote.

--secure MAKE_PKI (scripts/make-pki.sh) runs the DDS Security case instead, without a browser
(the page's side is the same): a viewer's susp web streams the vehicle and its commands are
refused by its permissions, an operator's are acknowledged as the operator's, an identity the
PKI lacks is a usage error.

Prints the figures the README quotes: the page's frames and redraws per second, the CPU of
susp web and chromium, and suspd's CPU with and without them. --screenshot PATH writes the
page as a PNG (docs/web-dash.png comes from it).
"""
import argparse
import base64
import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

CLK_TCK = os.sysconf("SC_CLK_TCK")


def fail(msg):
    print("FAIL: " + msg, flush=True)
    sys.exit(1)


def wait_for(pred, timeout_s, what, interval_s=0.05):
    """Polls pred() until it returns a true value (returned) or the deadline passes (fails)."""
    deadline = time.monotonic() + timeout_s
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() >= deadline:
            fail("timed out after %.0f s waiting for %s" % (timeout_s, what))
        time.sleep(interval_s)


def cpu_s(pid):
    """User + system CPU seconds of a process and its threads (children not included)."""
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def tree_cpu_s(root_pid):
    """CPU seconds of a process and every descendant (chromium is a dozen processes)."""
    total, todo = 0.0, [root_pid]
    while todo:
        pid = todo.pop()
        try:
            total += cpu_s(pid)
            with open("/proc/%d/task/%d/children" % (pid, pid)) as f:
                todo += [int(c) for c in f.read().split()]
        except (FileNotFoundError, ProcessLookupError):
            pass
    return total


def cpu_percent(pids_fn, window_s):
    """Mean CPU [% of one core] of pids_fn() over window_s of wall time."""
    t0, c0 = time.monotonic(), pids_fn()
    time.sleep(window_s)  # the measurement window itself, not a synchronisation
    return 100.0 * (pids_fn() - c0) / (time.monotonic() - t0)


class DevTools:
    """One DevTools websocket (RFC 6455, client side: masked text frames, no extensions)."""

    def __init__(self, url, timeout_s):
        m = re.match(r"ws://([^/:]+):(\d+)(/.*)", url)
        self.sock = socket.create_connection((m.group(1), int(m.group(2))), timeout=timeout_s)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(("GET %s HTTP/1.1\r\nHost: %s:%s\r\nUpgrade: websocket\r\n"
                           "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n" % (m.group(3), m.group(1), m.group(2), key)).encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                fail("DevTools closed the websocket handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n")[0]:
            fail("DevTools refused the websocket: %r" % head[:200])
        self.buf = head.split(b"\r\n\r\n", 1)[1]
        self.next_id = 0

    def _recv_exact(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 16)
            if not chunk:
                fail("DevTools closed the websocket")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def _send(self, text):
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        head = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else
                                bytes([0x80 | 126]) + struct.pack(">H", n) if n < 65536 else
                                bytes([0x80 | 127]) + struct.pack(">Q", n))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _recv_message(self):
        payload = b""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._recv_exact(8))[0]
            payload += self._recv_exact(n)
            if b0 & 0x80:
                return payload.decode()

    def call(self, method, **params):
        self.next_id += 1
        self._send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self._recv_message())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    fail("DevTools %s: %s" % (method, msg["error"]))
                return msg["result"]

    def evaluate(self, expression, await_promise=False):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=await_promise)
        return r["result"].get("value")


def http(url, data=None, headers=None):
    req = urllib.request.Request(url, data=data, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


def raw(port, method, path, headers=None, body=None, host=None):
    """One request with exactly these headers, the Host included (urllib sets its own): returns
    (status, {header name lower case: value}, body text). An event stream is not read."""
    import http.client
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        if host is not False:
            conn.putheader("Host", host or "127.0.0.1:%d" % port)
        for k, v in (headers or {}).items():
            conn.putheader(k, v)
        if body is not None:
            conn.putheader("Content-Type", "application/x-www-form-urlencoded")
            conn.putheader("Content-Length", str(len(body)))
        conn.endheaders(body)
        r = conn.getresponse()
        hdrs = {k.lower(): v for k, v in r.getheaders()}
        text = "" if "text/event-stream" in hdrs.get("content-type", "") else r.read().decode(errors="replace")
        return r.status, hdrs, text
    finally:
        conn.close()


TOKEN_RE = re.compile(r'<meta name="susp-token" content="([0-9a-f]*)">')


def page_token(port):
    """The token the page of the susp web on `port` carries ("" if none)."""
    status, _, page = raw(port, "GET", "/")
    m = TOKEN_RE.search(page)
    return m.group(1) if status == 200 and m else ""


def commands_accepted(susp, domain, extra=()):
    """The daemon's count of accepted commands, from susp status --json."""
    r = subprocess.run([susp, "--domain", str(domain), "--json", "status"] + list(extra), capture_output=True,
                       text=True, timeout=30)
    if r.returncode != 0:
        fail("susp status: %d %s" % (r.returncode, r.stderr))
    return json.loads(r.stdout)["commands_accepted"]


class Attacks:
    """The attacker's attempts, each judged refused or not; report() fails unless all were."""

    def __init__(self):
        self.tried, self.not_refused = 0, []

    def judge(self, what, refused, detail):
        self.tried += 1
        print("attack %2d: %s: %s (%s)" % (self.tried, what, "refused" if refused else "NOT REFUSED",
                                           str(detail)[:200]), flush=True)
        if not refused:
            self.not_refused.append(what)

    def http(self, what, port, method, path, expect, headers=None, body=None, host=None):
        """A raw request that must be answered `expect` (403, 421), with no CORS header, and
        without the vehicle's acknowledgement."""
        status, hdrs, text = raw(port, method, path, headers, body, host)
        cors = [h for h in hdrs if h.startswith("access-control-")]
        self.judge(what, status == expect and not cors and '"accepted"' not in text,
                   "%d %s%s" % (status, text.strip(), "; CORS headers %s" % cors if cors else ""))
        return status, hdrs, text

    def report(self):
        print("attacks: %d of %d refused" % (self.tried - len(self.not_refused), self.tried), flush=True)
        if self.not_refused:
            fail("attacks not refused: " + "; ".join(self.not_refused))


def http_attacks(att, port, token):
    """Raw HTTP against a `susp web --allow-commands` on `port` whose page carries `token`."""
    inject = b"vehicle=car1&verb=inject&sensor=force_fr&kind=breakdown"
    evil = {"Origin": "http://evil.example"}
    att.http("the reported reproduction: Origin http://evil.example, X-Susp-Command: 1", port, "POST",
             "/command", 403, dict(evil, **{"X-Susp-Command": "1"}), inject)
    att.http("X-Susp-Command: 1 with no Origin and no token", port, "POST", "/command", 403,
             {"X-Susp-Command": "1"}, inject)
    wrong = (token[:-1] + ("0" if token[-1:] != "0" else "1")) if token else "0" * 64
    att.http("a wrong token (its last digit changed)", port, "POST", "/command", 403, {"X-Susp-Token": wrong},
             inject)
    att.http("a wrong token (128 bits of zeros)", port, "POST", "/command", 403, {"X-Susp-Token": "0" * 32},
             inject)
    att.http("an empty token", port, "POST", "/command", 403, {"X-Susp-Token": ""}, inject)
    att.http("the token as a form field, not the header", port, "POST", "/command", 403, {},
             inject + b"&token=" + token.encode() + b"&X-Susp-Token=" + token.encode())
    att.http("a forged Origin with the right token", port, "POST", "/command", 403,
             dict(evil, **{"X-Susp-Token": token}), inject)
    att.http("Origin null (a sandboxed frame) with the right token", port, "POST", "/command", 403,
             {"Origin": "null", "X-Susp-Token": token}, inject)
    att.http("an Origin on another port of this machine, with the right token", port, "POST", "/command", 403,
             {"Origin": "http://127.0.0.1:%d" % (port + 1 if port < 65535 else port - 1), "X-Susp-Token": token},
             inject)
    rebound = "evil.example:%d" % port
    att.http("rebinding: POST /command under Host %s, with the right token" % rebound, port, "POST", "/command",
             421, {"X-Susp-Token": token}, inject, host=rebound)
    _, _, text = att.http("rebinding: GET / (the page and its token) under Host " + rebound, port, "GET", "/",
                          421, host=rebound)
    if token and token in text:
        att.judge("the token in the refusal's body", False, text)
    att.http("rebinding: GET /events (the telemetry) under Host " + rebound, port, "GET", "/events", 421,
             host=rebound)
    att.http("rebinding, the attacker's page's own origin: Origin http://%s" % rebound, port, "GET", "/events",
             421, {"Origin": "http://" + rebound}, host=rebound)
    att.http("Host 127.0.0.1 on another port", port, "GET", "/", 421,
             host="127.0.0.1:%d" % (port + 1 if port < 65535 else port - 1))
    att.http("no Host header", port, "GET", "/", 421, host=False)
    status, hdrs, _ = raw(port, "OPTIONS", "/command", {"Origin": "http://evil.example",
                                                         "Access-Control-Request-Method": "POST",
                                                         "Access-Control-Request-Headers": "x-susp-command"})
    cors = {h: v for h, v in hdrs.items() if h.startswith("access-control-")}
    att.judge("CORS preflight from http://evil.example for x-susp-command", not (200 <= status < 300) and not cors,
              "%d %s" % (status, cors))
    status, hdrs, _ = raw(port, "OPTIONS", "/command", {"Origin": "http://evil.example",
                                                         "Access-Control-Request-Method": "POST",
                                                         "Access-Control-Request-Headers": "x-susp-token"})
    cors = {h: v for h, v in hdrs.items() if h.startswith("access-control-")}
    att.judge("CORS preflight from http://evil.example for x-susp-token", not (200 <= status < 300) and not cors,
              "%d %s" % (status, cors))


def evil_site():
    """The attacker's web site: one empty page on any path, on a free port of this machine (the
    browser reaches it as evil.example). Returns its port; it serves until the test exits."""
    import http.server
    import threading

    class Page(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            body = b"<!doctype html><title>evil</title><body>a page of another site</body>"
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Page)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    return httpd.server_address[1]


def open_tab(dt_port, url):
    """A new chromium tab on `url`, driven over its own DevTools websocket."""
    req = urllib.request.Request("http://127.0.0.1:%d/json/new?%s" % (dt_port, url), method="PUT")
    with urllib.request.urlopen(req, timeout=30) as r:
        target = json.loads(r.read().decode())
    tab = DevTools(target["webSocketDebuggerUrl"], 30)
    host = re.match(r"http://([^/]+)/", url).group(1)
    wait_for(lambda: tab.evaluate("document.readyState === 'complete' && location.host === %s" % json.dumps(host)),
             30, "the tab on " + url)
    return tab


# The attacker's script, run in a page of another origin: each attempt ends in a word saying
# whether it could send and read ("answered ...", "read: ...") or not ("refused: ...").
CROSS_SITE_JS = """(async () => {
  const T = %s;
  const body = () => new URLSearchParams({vehicle: "car1", verb: "inject", sensor: "force_fr", kind: "breakdown"});
  const tryFetch = (url, opts) => fetch(url, opts).then(
      async (r) => "answered " + r.status + " " + (await r.text()).slice(0, 160), (e) => "refused: " + e);
  const out = {};
  out.cors_post = await tryFetch(T + "/command", {method: "POST", headers: {"X-Susp-Command": "1"}, body: body()});
  out.read_page = await tryFetch(T + "/", {});
  out.no_cors_post = await fetch(T + "/command", {method: "POST", mode: "no-cors", body: body()}).then(
      (r) => "sent, answer unreadable (" + r.type + ")", (e) => "refused: " + e);
  out.form_post = await new Promise((res) => {
    const sink = document.createElement("iframe");
    sink.name = "sink";
    document.body.appendChild(sink);
    const f = document.createElement("form");
    f.method = "POST"; f.action = T + "/command"; f.target = "sink";
    for (const [k, v] of body()) {
      const i = document.createElement("input"); i.name = k; i.value = v; f.appendChild(i);
    }
    document.body.appendChild(f);
    sink.onload = () => res("submitted, answer unreadable");
    setTimeout(() => res("submitted, no load in 10 s"), 10000);
    f.submit();
  });
  out.events = await new Promise((res) => {
    const es = new EventSource(T + "/events");
    const done = (v) => { es.close(); res(v); };
    es.onmessage = (e) => done("read: " + e.data.slice(0, 80));
    es.onerror = () => done("refused: error event");
    setTimeout(() => done("refused: no frame in 5 s"), 5000);
  });
  return JSON.stringify(out);
})()"""

# Run in the page of the attacker's name rebound to susp web's address and port: same origin
# as far as the browser knows, so only the Host check stands.
REBOUND_JS = """(async () => {
  const body = new URLSearchParams({vehicle: "car1", verb: "inject", sensor: "force_fr", kind: "breakdown"});
  const status = (p) => p.then(async (r) => "answered " + r.status + " " + (await r.text()).slice(0, 160),
                               (e) => "refused: " + e);
  const out = {};
  out.page = await status(fetch("/"));
  out.events = await fetch("/events").then((r) => { const s = r.status; r.body.cancel(); return "answered " + s; },
                                           (e) => "refused: " + e);
  out.command = await status(fetch("/command", {method: "POST", headers: {"X-Susp-Command": "1"}, body}));
  out.dashboard_served = document.getElementById("acc0") !== null;
  return JSON.stringify(out);
})()"""


def browser_attacks(att, dt_port, port):
    """From chromium, the browser the page is open in: a page of another site (evil.example on
    another port) and the attacker's name rebound to susp web's own address and port."""
    evil = open_tab(dt_port, "http://evil.example:%d/" % evil_site())
    out = json.loads(evil.evaluate(CROSS_SITE_JS % json.dumps("http://127.0.0.1:%d" % port), True))
    # What the attacker's page can read; whether a send took effect is judged by the daemon.
    att.judge("browser, another site: fetch POST /command with X-Susp-Command (preflighted), its answer",
              out["cors_post"].startswith("refused"), out["cors_post"])
    att.judge("browser, another site: fetch GET / (the page, its token)", out["read_page"].startswith("refused"),
              out["read_page"])
    att.judge("browser, another site: EventSource /events (the telemetry)", out["events"].startswith("refused"),
              out["events"])
    # These two send without being able to read the answer: the daemon's count judges them.
    print("browser, another site: no-cors fetch POST /command: %s; form POST: %s"
          % (out["no_cors_post"], out["form_post"]), flush=True)
    rebound = open_tab(dt_port, "http://evil.example:%d/" % port)
    out = json.loads(rebound.evaluate(REBOUND_JS, True))
    att.judge("browser, rebinding: the page at http://evil.example:%d/" % port, not out["dashboard_served"],
              rebound.evaluate("document.body.innerText.slice(0, 200)"))
    for k in ("page", "events", "command"):
        att.judge("browser, rebinding: same-origin fetch of /" + ("" if k == "page" else k),
                  out[k].startswith("answered 421") or out[k].startswith("refused"), out[k])


class Proc:
    """A child process with its output in a file; killed at exit if still running."""
    all = []

    def __init__(self, args, log):
        self.log = log
        self.p = subprocess.Popen(args, stdout=open(log, "w"), stderr=subprocess.STDOUT,
                                  start_new_session=True)
        Proc.all.append(self)

    def text(self):
        with open(self.log, errors="replace") as f:
            return f.read()

    def stop(self, timeout_s=10):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
            try:
                return self.p.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                return self.p.wait()
        return self.p.returncode


def cleanup():
    for p in reversed(Proc.all):
        if p.p.poll() is None:
            try:
                os.killpg(p.p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.p.wait()


def start_web(susp, domain, scratch, name, extra):
    web = Proc([susp, "web", "--domain", str(domain), "--port", "0"] + extra,
               os.path.join(scratch, name + ".log"))
    m = wait_for(lambda: re.search(r"http://127\.0\.0\.1:(\d+)/", web.text()) or web.p.poll() is not None,
                 15, "susp web to serve")
    if m is True:
        fail("susp web ended: " + web.text())
    return web, int(m.group(1))


def frame_where(port, pred, timeout_s, vehicle=None):
    """Reads /events until a frame satisfies pred (returned); fails at the deadline."""
    import http.client
    deadline = time.monotonic() + timeout_s
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout_s)
    conn.request("GET", "/events" + ("?vehicle=" + vehicle if vehicle else ""))
    r = conn.getresponse()
    if r.status != 200 or "text/event-stream" not in r.getheader("Content-Type", ""):
        fail("/events: %d %s" % (r.status, r.getheader("Content-Type")))
    try:
        while time.monotonic() < deadline:
            line = r.fp.readline().decode()
            if not line:
                break
            if line.startswith("data: {"):
                f = json.loads(line[6:])
                if pred(f):
                    return f
    finally:
        conn.close()
    fail("no frame as expected on /events within %.0f s" % timeout_s)


def secure(a, scratch):
    d = str(a.domain)
    pki = os.path.join(scratch, "pki")
    r = subprocess.run([a.secure, "--force", pki], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        fail("make-pki.sh: " + r.stdout + r.stderr)
    sec = lambda who: ["--security", pki, "--identity", who]
    Proc([a.suspd, "--domain", d, "--pace", "realtime", "--publish-rate", "1000", "--quiet"] + sec("suspd"),
         os.path.join(scratch, "suspd.log"))
    wait_for(lambda: subprocess.run([a.susp, "--domain", d, "--timeout", "2", "status"] + sec("viewer"),
                                    capture_output=True).returncode == 0, 60, "suspd's status (viewer)")
    inject = b"verb=inject&sensor=heave&kind=offset&value=0.05"
    # A viewer sees the vehicle; its commands are refused by its DDS permissions.
    viewer, vport = start_web(a.susp, a.domain, scratch, "web_viewer", ["--allow-commands"] + sec("viewer"))
    frame_where(vport, lambda f: f["alive"] and f["state"] is not None, 30)
    status, body = http("http://127.0.0.1:%d/command" % vport, inject, {"X-Susp-Token": page_token(vport)})
    ans = json.loads(body)
    if ans.get("sent") is not False or "refused: identity 'viewer' may not publish" not in ans.get("error", ""):
        fail("a viewer's command: %s" % body)
    viewer.stop()
    # An operator's command is acknowledged as the operator's, and the stream shows it.
    op, oport = start_web(a.susp, a.domain, scratch, "web_operator", ["--allow-commands"] + sec("operator"))
    frame_where(oport, lambda f: f["alive"] and f["state"] is not None, 30)
    # The reported way around DDS Security: any page the operator's browser opens sends a
    # command as the operator. Refused, and the daemon accepts nothing.
    accepted0 = commands_accepted(a.susp, d, sec("viewer"))
    status, _, body = raw(oport, "POST", "/command", {"Origin": "http://evil.example", "X-Susp-Command": "1"},
                          b"vehicle=car1&verb=inject&sensor=force_fr&kind=breakdown")
    if status != 403 or "Origin 'http://evil.example'" not in body:
        fail("a page of another site commanding as the operator: %d %r" % (status, body))
    status, body = http("http://127.0.0.1:%d/command" % oport, inject, {"X-Susp-Token": page_token(oport)})
    ans = json.loads(body)
    if ans.get("accepted") is not True or "(by operator)" not in ans.get("reason", ""):
        fail("an operator's command: %s" % body)
    frame_where(oport, lambda f: f["state"] and "heave:offset" in f["state"]["faults"], 15)
    st = wait_for(lambda: (lambda r: json.loads(r.stdout) if r.returncode == 0 and "heave:offset" in r.stdout
                           else None)(subprocess.run([a.susp, "--domain", d, "--json", "status"] + sec("viewer"),
                                                     capture_output=True, text=True, timeout=30)),
                  15, "a status with the operator's fault")
    if st["commands_accepted"] != accepted0 + 1:
        fail("accepted commands %d -> %d: expected the operator's own one only" % (accepted0, st["commands_accepted"]))
    if op.stop() != 0:
        fail("susp web (operator) did not exit 0 on SIGINT")
    # An identity the PKI does not have: a usage error before anything is served.
    r = subprocess.run([a.susp, "web", "--domain", d, "--port", "0"] + sec("nobody"), capture_output=True,
                       text=True, timeout=60)
    if r.returncode != 2 or "--identity nobody: not an identity" not in r.stderr:
        fail("an unknown identity: rc %d, %r" % (r.returncode, r.stderr))
    print("ok")


def full_rate_checks(a, dt, stats, d):
    """The page's data (the frames' envelopes, docs/web.md): a one-sample outlier of the stream
    is in the page's data; no frame's step range is skipped; the plots fill, the heave picture
    has its three series; pause freezes the plots; the window control sets the span; the
    export holds the visible rows."""
    st = lambda: json.loads(stats())
    js = lambda expr: json.loads(dt.evaluate("JSON.stringify(%s)" % expr))
    # The widest window, so the plots go on filling for the checks below.
    dt.evaluate("(() => { const w = document.getElementById('window'); w.value = 60; "
                "w.dispatchEvent(new Event('input')); })()")
    if st()["series"][0] != ["z true", "z measured", "z estimated (observer)"]:
        fail("the heave picture's series: %s" % st()["series"][0])
    # Plots that receive data: every plot's data grows.
    l0 = wait_for(lambda: (lambda v: v if v["lens"][0] > 0 else None)(st()), 15, "plots with data")["lens"]
    wait_for(lambda: all(n > m for n, m in zip(st()["lens"], l0)), 15, "every plot's data to grow from %s" % l0)

    # No step range skipped: over a window, each frame began where the one before it ended
    # (the page counts the frames that did not: gaps), and every sample of the stream went
    # into an envelope: the samples counted are the steps covered over the stride.
    f0 = st()
    target = f0["frames"] + int(2 * a.rate_hz)
    f1 = wait_for(lambda: (lambda v: v if v["frames"] >= target else None)(st()), 30, "2 s of frames")
    stride = f1["span"]["stride"]
    covered = (f1["span"]["last"] - f0["span"]["last"]) // stride
    print("full rate: frames %d -> %d, samples %d over steps %d -> %d (stride %d: %d expected), frames "
          "missed %d, samples lost %d" % (f0["frames"], f1["frames"], f1["samples"] - f0["samples"],
                                          f0["span"]["last"], f1["span"]["last"], stride, covered, f1["gaps"],
                                          f1["lost"]), flush=True)
    if f1["gaps"] != 0 or f1["missed"] != 0:
        fail("frames whose step range does not follow the one before: %d (missed by the stream: %d)"
             % (f1["gaps"], f1["missed"]))
    if f1["lost"] != 0 or f1["samples"] - f0["samples"] != covered:
        fail("samples missing from the envelopes: %d lost, %d received for %d steps / %d"
             % (f1["lost"], f1["samples"] - f0["samples"], covered, stride))

    # A one-sample outlier: the heave sensor 0.3 m off for one published sample (1 ms: ten
    # 10 kHz steps hold one sample of the 1 kHz stream). Every frame covers about 33 samples,
    # so the newest values alone would show it once in 33; the envelope must hold it.
    r = subprocess.run([a.susp, "--domain", d, "--json", "inject", "--sensor", "heave", "--kind", "offset",
                        "--value", "0.3", "--for", "0.001"], capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        fail("susp inject (the outlier): %d %s" % (r.returncode, r.stderr))
    at = json.loads(r.stdout)["effect_step"]
    wait_for(lambda: st()["span"]["last"] > at + 100 * stride, 15, "frames past the outlier's step %d" % at)
    peak = js("suspPeak('z_measured_m', %d)" % at)
    true = js("suspPeak('z_true_m', %d)" % at)
    print("outlier at step %d: the envelope's peak of z measured %.4f m (z true at most %.4f m); the newest "
          "values' peak %.4f m" % (at, peak["hi"], true["hi"], peak["last"]), flush=True)
    if not peak["hi"] > true["hi"] + 0.25:
        fail("the one-sample outlier (+0.3 m at step %d) is not in the page's envelope: %s" % (at, peak))

    # Pause freezes the plots (data still arrives); resume draws what came meanwhile.
    dt.evaluate("document.getElementById('pause').click()")
    p0 = st()
    v0 = js("suspView()")
    target = p0["frames"] + int(a.rate_hz)
    p1 = wait_for(lambda: (lambda v: v if v["frames"] >= target else None)(st()), 15, "1 s of frames, paused")
    if not p1["paused"] or p1["lens"] != p0["lens"] or js("suspView()") != v0:
        fail("paused, the plots changed: %s %s -> %s %s" % (p0["lens"], v0, p1["lens"], js("suspView()")))
    dt.evaluate("document.getElementById('pause').click()")
    wait_for(lambda: js("suspView()")[0][1] > v0[0][1], 15, "the plots moving again after resume")

    # Zoom: a drag across the heave picture narrows its x range to the dragged part and pauses;
    # resume goes back to the live window.
    box = js("document.querySelector('#heave .u-over').getBoundingClientRect()")
    before = js("suspView()")[0]
    y = box["y"] + box["height"] / 2
    x0, x1 = box["x"] + 0.25 * box["width"], box["x"] + 0.5 * box["width"]
    dt.call("Input.dispatchMouseEvent", type="mouseMoved", x=x0, y=y)
    dt.call("Input.dispatchMouseEvent", type="mousePressed", x=x0, y=y, button="left", clickCount=1)
    for k in range(1, 6):
        dt.call("Input.dispatchMouseEvent", type="mouseMoved", x=x0 + (x1 - x0) * k / 5, y=y, button="left")
    dt.call("Input.dispatchMouseEvent", type="mouseReleased", x=x1, y=y, button="left", clickCount=1)
    # uPlot applies the drag's scale and calls the select hook (which pauses) in separate steps:
    # wait for both, each read in the same evaluation.
    zoomed, zoom_paused = wait_for(
        lambda: (lambda v, pz: (v, pz) if v[1] - v[0] < 0.5 * (before[1] - before[0]) and pz else None)(
            *js("[suspView()[0], suspWeb.paused]")), 10, "the heave picture zoomed by the drag and paused")
    if not zoom_paused or not before[0] < zoomed[0] < zoomed[1] < before[1] + 1.0:
        fail("the drag: paused %s, x range %s -> %s" % (zoom_paused, before, zoomed))
    print("zoom: the drag narrowed %.2f s to %.2f s and paused" % (before[1] - before[0], zoomed[1] - zoomed[0]),
          flush=True)
    dt.evaluate("document.getElementById('pause').click()")
    wait_for(lambda: abs((lambda v: v[1] - v[0])(js("suspView()")[0]) - (before[1] - before[0])) < 1e-9, 10,
             "the live window again after resume")

    # The window control sets the visible span of every plot.
    dt.evaluate("(() => { const w = document.getElementById('window'); w.value = 2; "
                "w.dispatchEvent(new Event('input')); })()")
    spans = [x1 - x0 for x0, x1 in js("suspView()")]
    if any(abs(sp - 2.0) > 1e-9 for sp in spans):
        fail("window 2 s: the plots span %s" % spans)
    # The export: the visible window's rows, one per frame, every shown signal's min, max, last.
    dt.evaluate("document.getElementById('pause').click()")
    view, lens = js("suspView()")[0], st()["lens"][0]
    csv = dt.evaluate("exportCsv()")
    lines = [l for l in csv.splitlines() if not l.startswith("#")]
    header, rows = lines[0].split(","), [l.split(",") for l in lines[1:]]
    if header[:2] != ["t_s", "step"] or "z_measured_m_max" not in header or "force_fr_n_min" not in header:
        fail("the export's header: %s" % header[:8])
    if len(rows) != lens or not rows or not all(view[0] <= float(r[0]) <= view[1] for r in rows) or \
            any(len(r) != len(header) for r in rows):
        fail("the export: %d rows for %d visible points in %s" % (len(rows), lens, view))
    # The choice of signals: z measured unticked is neither plotted nor exported.
    dt.evaluate("(() => { const b = document.getElementById('sig-1'); b.checked = false; "
                "b.dispatchEvent(new Event('change')); })()")
    shown = dt.evaluate("heavePlot.u.series[2].show")
    cols = [l for l in dt.evaluate("exportCsv()").splitlines() if not l.startswith("#")][0].split(",")
    if shown or "z_measured_m_max" in cols or "z_true_m_max" not in cols:
        fail("z measured unticked: still shown %s, exported %s" % (shown, cols[:10]))
    dt.evaluate("(() => { const b = document.getElementById('sig-1'); b.checked = true; "
                "b.dispatchEvent(new Event('change')); })()")
    print("export: %d rows x %d columns for the %.1f s window %.3f..%.3f s" % (len(rows), len(header),
                                                                            view[1] - view[0], *view), flush=True)
    dt.evaluate("document.getElementById('pause').click()")
    dt.evaluate("(() => { const w = document.getElementById('window'); w.value = 10; "
                "w.dispatchEvent(new Event('input')); })()")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--suspd", required=True)
    ap.add_argument("--susp", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    ap.add_argument("--screenshot", help="write the page as a PNG here")
    ap.add_argument("--rate-hz", type=float, default=30)
    ap.add_argument("--window-s", type=float, default=3.0, help="measurement windows [s]")
    ap.add_argument("--secure", metavar="MAKE_PKI", help="the DDS Security case, with this make-pki.sh")
    a = ap.parse_args()
    scratch = tempfile.mkdtemp(prefix="test_web_")
    d = str(a.domain)
    if a.secure:
        try:
            secure(a, scratch)
        finally:
            cleanup()
            shutil.rmtree(scratch, ignore_errors=True)
        return
    try:
        # Bad input first: no server needed for these.
        r = subprocess.run([a.susp, "web", "--bind", "localhost:80"], capture_output=True, text=True, timeout=20)
        if r.returncode != 2 or "--bind 'localhost:80': expected an IPv4 address" not in r.stderr:
            fail("bad --bind: rc %d, %r" % (r.returncode, r.stderr))
        # Beyond this machine only when asked for: refused before anything listens.
        for bind in ("0.0.0.0", "192.0.2.1"):
            try:
                r = subprocess.run([a.susp, "web", "--domain", d, "--bind", bind, "--port", "0", "--allow-commands"],
                                   capture_output=True, text=True, timeout=20)
            except subprocess.TimeoutExpired:
                fail("--bind %s without --allow-remote: still serving after 20 s, expected a usage error" % bind)
            if r.returncode != 2 or ("web --bind %s: not a loopback address" % bind) not in r.stderr or \
                    "needs --allow-remote" not in r.stderr:
                fail("--bind %s without --allow-remote: rc %d, %r" % (bind, r.returncode, r.stderr))

        server = Proc([a.suspd, "--domain", d, "--pace", "realtime", "--publish-rate", "1000", "--quiet"],
                      os.path.join(scratch, "suspd.log"))
        # Readiness: the server answers a status.
        wait_for(lambda: subprocess.run([a.susp, "--domain", d, "--timeout", "2", "status"],
                                        capture_output=True).returncode == 0, 30, "suspd's status")
        idle_cpu = cpu_percent(lambda: cpu_s(server.p.pid), a.window_s)

        # Read-only: the page is served, commands are refused.
        ro, ro_port = start_web(a.susp, a.domain, scratch, "web_ro", [])
        status, page = http("http://127.0.0.1:%d/" % ro_port)
        # The page with its plotting library in it (uPlot, embedded at build time).
        if status != 200 or 'id="acc0"' not in page or 'id="heave"' not in page or \
                "https://github.com/leeoniya/uPlot (v" not in page:
            fail("the page: %d %r" % (status, page[:200]))
        if re.search(r"(src|href)=\"(https?:)?//", page):
            fail("the page loads something from elsewhere: the machine may have no internet")
        # The page carries its token (256 bits, hex), may not be framed by another site, and
        # no answer has a CORS header.
        ro_token = page_token(ro_port)
        if not re.fullmatch(r"[0-9a-f]{64}", ro_token):
            fail("the page's token: %r, expected 64 hex digits" % ro_token)
        _, hdrs, _ = raw(ro_port, "GET", "/")
        if hdrs.get("x-frame-options") != "DENY" or "frame-ancestors 'none'" not in \
                hdrs.get("content-security-policy", "") or any(h.startswith("access-control-") for h in hdrs):
            fail("the page's headers: %s" % hdrs)
        status, body = http("http://127.0.0.1:%d/command" % ro_port, b"verb=mode&mode=passive",
                            {"X-Susp-Command": "1"})
        if status != 403 or "read-only" not in body:
            fail("a command to a read-only susp web: %d %r" % (status, body))
        # The port it holds is in use for a second one: the error names the address and why.
        r = subprocess.run([a.susp, "web", "--domain", d, "--port", str(ro_port)], capture_output=True,
                           text=True, timeout=20)
        if r.returncode != 2 or ("cannot listen on 127.0.0.1:%d" % ro_port) not in r.stderr or \
                "Address already in use" not in r.stderr:
            fail("port in use: rc %d, %r" % (r.returncode, r.stderr))
        ro.stop()

        web, port = start_web(a.susp, a.domain, scratch, "web", ["--allow-commands", "--rate-hz", str(a.rate_hz)])
        status, body = http("http://127.0.0.1:%d/command" % port, b"verb=mode&mode=passive")
        if status != 403 or "no X-Susp-Token: expected this susp web's token" not in body:
            fail("a command without the page's token: %d %r" % (status, body))
        token = page_token(port)
        if not token or token == ro_token:
            fail("each susp web draws its own token: %r, then %r" % (ro_token, token))

        profile = os.path.join(scratch, "chromium")
        browser = Proc([a.chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                        "--disable-extensions", "--window-size=1780,1000", "--hide-scrollbars",
                        "--remote-debugging-port=0", "--user-data-dir=" + profile,
                        # The attacker's name, resolved to this machine (what DNS rebinding does).
                        "--host-resolver-rules=MAP evil.example 127.0.0.1",
                        "http://127.0.0.1:%d/" % port], os.path.join(scratch, "chromium.log"))
        active = os.path.join(profile, "DevToolsActivePort")
        wait_for(lambda: os.path.exists(active) and len(open(active).read().split()) >= 2, 60,
                 "chromium's DevTools port")
        dt_port = int(open(active).read().split()[0])

        def page_ws():
            try:
                _, targets = http("http://127.0.0.1:%d/json/list" % dt_port)
            except OSError:
                return None
            pages = [t for t in json.loads(targets) if t.get("type") == "page" and str(port) in t.get("url", "")]
            return pages[0]["webSocketDebuggerUrl"] if pages else None

        dt = DevTools(wait_for(page_ws, 60, "the page's DevTools target"), 30)
        stats = lambda: dt.evaluate("window.suspWeb ? JSON.stringify(window.suspWeb) : ''")
        s0 = json.loads(wait_for(lambda: (lambda v: v if v and json.loads(v)["frames"] >= 5 else None)(stats()),
                                 60, "the page's first frames"))

        # Every control (and the commands) above the fold of a 900 px high window.
        below = dt.evaluate("['controls', 'commands'].filter((id) => "
                            "document.getElementById(id).getBoundingClientRect().bottom > 900).join()")
        if below:
            fail("controls below the fold at 900 px: " + below)

        # The plots receive data: frames, redraws and the step grow; measured over a window,
        # with the CPU of each process over the same window.
        t0, f0 = time.monotonic(), json.loads(stats())
        c_server, c_web, c_browser = cpu_s(server.p.pid), cpu_s(web.p.pid), tree_cpu_s(browser.p.pid)
        time.sleep(a.window_s)  # the measurement window itself
        f1, t1 = json.loads(stats()), time.monotonic()
        dt_s = t1 - t0
        server_cpu = 100 * (cpu_s(server.p.pid) - c_server) / dt_s
        web_cpu = 100 * (cpu_s(web.p.pid) - c_web) / dt_s
        browser_cpu = 100 * (tree_cpu_s(browser.p.pid) - c_browser) / dt_s
        frames_hz = (f1["frames"] - f0["frames"]) / dt_s
        draws_hz = (f1["draws"] - f0["draws"]) / dt_s
        data_hz = (f1["data_frames"] - f0["data_frames"]) / dt_s  # frames that brought samples
        # The stream reaches the plots: frames, redraws and the step grow. A wait on that, not a
        # rate: a starved machine slows the page, a stalled stream never moves it.
        wait_for(lambda: (lambda f: f if f["step"] > f0["step"] and f["draws"] > f0["draws"]
                           and f["frames"] >= f0["frames"] + 5 else None)(json.loads(stats())),
                 60, "the page's data moving (frames, redraws and step growing)")
        with open("/proc/loadavg") as f:
            load = f.read().split()[0]
        nav = json.loads(dt.evaluate("JSON.stringify(performance.getEntriesByType('navigation')[0])"))
        print("figures: page ready (first frame with a state drawn) %.0f ms after the page's answer "
              "arrived (%.0f ms after navigation began; chromium sent the request at %.0f ms)"
              % (f1["ready_ms"] - nav["responseEnd"], f1["ready_ms"], nav["requestStart"]), flush=True)
        print("figures: %.1f frames/s brought new samples (a server behind realtime sends some without); "
              "a redraw of the six plots took %.1f ms on average"
              % (data_hz, (f1["draw_ms"] - f0["draw_ms"]) / max(1, f1["draws"] - f0["draws"])), flush=True)
        print("figures: page %.1f frames/s, %.1f redraws/s (--rate-hz %g; step %d -> %d in %.1f s); "
              "CPU [%% of a core]: susp web %.1f, chromium %.1f, suspd %.1f with the page vs %.1f "
              "before susp web; load average %s"
              % (frames_hz, draws_hz, a.rate_hz, f0["step"], f1["step"], dt_s, web_cpu, browser_cpu,
                 server_cpu, idle_cpu, load), flush=True)
        # Decimated: never much above --rate-hz (the daemon publishes 1 000 samples/s). A ceiling
        # only: a loaded machine can slow the page, never speed it up, so no load fails it. No
        # floor on the rate: at load 11 on 2 cores the page got 10 frames/s of 30, and whether
        # the stream moves at all is the wait above (the README's figures are measured, not this).
        if frames_hz > 1.25 * a.rate_hz:
            fail("the page got %.1f frames/s, more than --rate-hz %g: not decimated" % (frames_hz, a.rate_hz))

        # The page's data: full rate, no frame lost, plots that fill (docs/web.md).
        full_rate_checks(a, dt, stats, d)

        # Road holding (docs/tyre.md): the tyres as the status has them, and the wheels in the air
        # at the newest sample. The server runs the paper's linear tyre: no wheel ever leaves.
        tyres = wait_for(lambda: (lambda v: v if "in the air now" in v else None)(json.loads(stats())["tyres"]),
                         30, "the tyres on the page")
        # With road holding beside it: each tyre's load RMS over its static load and the peak
        # travel over the stroke so far, the active car's on the paper's road (above 0).
        corners = r" fr ([0-9.]+) fl ([0-9.]+) rr ([0-9.]+) rl ([0-9.]+)"
        m = re.fullmatch(r"linear \(the paper's: no wheel leaves\); load RMS / static" + corners +
                         r"; travel peak / stroke" + corners + r"; in the air now: none", tyres)
        if not m or not all(float(v) > 0 for v in m.groups()):
            fail("the page's tyres: %r" % tyres)

        # A fault injected with susp inject shows on the page.
        r = subprocess.run([a.susp, "--domain", d, "inject", "--sensor", "heave", "--kind", "offset",
                            "--value", "0.05"], capture_output=True, text=True, timeout=30)
        if r.returncode != 0:
            fail("susp inject: %d %s" % (r.returncode, r.stderr))
        wait_for(lambda: "heave:offset" in (json.loads(stats())["faults"] or ""), 15,
                 "the injected fault on the page")
        if "heave:offset" not in dt.evaluate("document.getElementById('faults').textContent"):
            fail("the faults field does not show heave:offset")

        # A command from the page: checked as susp's (a bad name is not sent), then sent and
        # acknowledged, and its effect shows.
        dt.evaluate("send({verb: 'inject', sensor: 'heavy', kind: 'offset', value: '1'})")
        wait_for(lambda: "is not a sensor" in json.loads(stats())["ack"], 15, "the page's usage error")
        dt.evaluate("send({verb: 'clear', sensor: 'heave'})")
        wait_for(lambda: json.loads(stats())["ack"].startswith("accepted: "), 15, "the page's ack")
        wait_for(lambda: json.loads(stats())["faults"] == "none", 15, "the cleared fault on the page")
        dt.evaluate("send({verb: 'ftc', state: 'on'})")
        wait_for(lambda: json.loads(stats())["ack"].startswith("accepted: ftc on"), 15, "the ftc ack")

        # The attacker, over raw HTTP and from pages of another site in this browser: every
        # attempt refused, and the daemon accepts none of them (its count, read from a status
        # that already shows the ftc command, moves only by the page's own click below).
        def status_json():
            r = subprocess.run([a.susp, "--domain", d, "--json", "status"], capture_output=True, text=True,
                               timeout=30)
            return json.loads(r.stdout) if r.returncode == 0 else None
        accepted0 = wait_for(lambda: (lambda st: st if st and st["ftc_enabled"] else None)(status_json()), 15,
                             "a status with ftc on")["commands_accepted"]
        att = Attacks()
        http_attacks(att, port, token)
        browser_attacks(att, dt_port, port)
        # The real page, clicked: its inject button sends the form with the page's token.
        dt.evaluate("(() => { const t = document.getElementById('c-target'); t.value = 'force_fr'; t.onchange(); "
                    "document.getElementById('c-kind').value = 'breakdown'; "
                    "document.getElementById('c-value').value = ''; document.getElementById('c-for').value = ''; "
                    "document.getElementById('c-inject').scrollIntoView(); })()")
        box = json.loads(dt.evaluate("JSON.stringify(document.getElementById('c-inject').getBoundingClientRect())"))
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        for kind in ("mousePressed", "mouseReleased"):
            dt.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", clickCount=1)
        wait_for(lambda: json.loads(stats())["ack"].startswith("accepted: fault force_fr breakdown"), 15,
                 "the click's ack")
        # The acknowledgement says the step of effect, and the page's timeline shows the fault's
        # event at that step.
        ack = json.loads(dt.evaluate("JSON.stringify(window.suspAck)"))
        if ("step %d)" % ack["effect_step"]) not in json.loads(stats())["ack"]:
            fail("the click's ack does not say its step of effect %d: %r" % (ack["effect_step"],
                                                                            json.loads(stats())["ack"]))
        wait_for(lambda: any(e["step"] == ack["effect_step"] and e["text"] == "fault started: force_fr breakdown"
                             for e in json.loads(stats())["timeline"]), 15,
                 "the click's fault in the page's timeline at step %d" % ack["effect_step"])
        if ("(step %d): fault started: force_fr breakdown" % ack["effect_step"]) not in \
                dt.evaluate("document.getElementById('timeline').textContent"):
            fail("the timeline panel does not show the click's fault at step %d" % ack["effect_step"])
        st = wait_for(lambda: (lambda st: st if st and "force_fr:breakdown" in st["faults"] else None)(status_json()),
                      15, "a status with the click's fault")
        # Commands are taken in order, so this status counts every attack that came before: the
        # raw ones and the browser's (a preflighted, a no-cors and a form POST, the rebound one),
        # whose answers the attacker's page may not read but whose effect would count here.
        att.judge("every command the attacker sent, by the daemon's count of accepted commands",
                  st["commands_accepted"] == accepted0 + 1,
                  "%d -> %d, the click's one expected" % (accepted0, st["commands_accepted"]))
        att.report()
        dt.evaluate("send({verb: 'clear', all: '1'})")
        wait_for(lambda: json.loads(stats())["faults"] == "none", 15, "the faults cleared")

        if a.screenshot:
            # A fault to show, and time for the plots to fill their window.
            subprocess.run([a.susp, "--domain", d, "inject", "--sensor", "heave", "--kind", "breakdown"],
                           capture_output=True, timeout=30)
            wait_for(lambda: "heave:breakdown" in (json.loads(stats())["faults"] or ""), 15, "the breakdown")
            target = json.loads(stats())["frames"] + int(4 * a.rate_hz)
            wait_for(lambda: json.loads(stats())["frames"] >= target, 30, "4 s more of plots")
            dt.evaluate("window.scrollTo(0, 0)")  # the click above scrolled to the commands
            png = dt.call("Page.captureScreenshot", format="png")["data"]
            with open(a.screenshot, "wb") as f:
                f.write(base64.b64decode(png))
            print("screenshot: " + a.screenshot)

        # A second vehicle on the domain: listed, and the page shows it when picked.
        wait_for(lambda: json.loads(stats())["vehicles"] == ["car1"], 15, "the vehicle list [car1]")
        car2 = Proc([a.suspd, "--domain", d, "--vehicle", "car2", "--pace", "realtime", "--publish-rate", "100",
                     "--quiet"], os.path.join(scratch, "suspd_car2.log"))
        wait_for(lambda: json.loads(stats())["vehicles"] == ["car1", "car2"], 30, "car2 in the vehicle list")
        # The fleet overview: a row per vehicle, with its RTF and mode, in the table.
        wait_for(lambda: [(r["vehicle"], r["rtf"] is not None, bool(r["mode"])) for r in json.loads(stats())["fleet"]]
                 == [("car1", True, True), ("car2", True, True)], 30, "car1 and car2 in the fleet rows")
        rows = dt.evaluate("[...document.querySelectorAll('#fleet tr')].map((r) => r.children[0].textContent + ' ' + "
                           "(r.querySelector('polyline') ? 'sparkline' : '')).join()")
        if rows != "car1 sparkline,car2 sparkline":
            fail("the fleet table: %r" % rows)
        dt.evaluate("(() => { const s = document.getElementById('vehicle'); s.value = 'car2'; "
                    "s.onchange({target: s}); })()")
        wait_for(lambda: json.loads(stats())["vehicle"] == "car2", 15, "the page showing car2")
        car2.stop()

        browser.stop()
        if web.stop() != 0:
            fail("susp web did not exit 0 on SIGINT: " + web.text())

        # --allow-remote: every interface, with a warning; the Host check still holds.
        remote = Proc([a.susp, "web", "--domain", d, "--port", "0", "--bind", "0.0.0.0", "--allow-remote"],
                      os.path.join(scratch, "web_remote.log"))
        m = wait_for(lambda: re.search(r"http://0\.0\.0\.0:(\d+)/", remote.text()) or remote.p.poll() is not None,
                     15, "susp web --allow-remote to serve")
        if m is True:
            fail("susp web --allow-remote ended: " + remote.text())
        rport = int(m.group(1))
        if "warning: --allow-remote: serving on 0.0.0.0:%d over plain HTTP" % rport not in remote.text():
            fail("no --allow-remote warning: " + remote.text())
        for host, expect in (("127.0.0.1:%d" % rport, 200), ("localhost:%d" % rport, 200),
                             ("evil.example:%d" % rport, 421)):
            status, _, body = raw(rport, "GET", "/", host=host)
            if status != expect:
                fail("--bind 0.0.0.0, Host %s: %d %r, expected %d" % (host, status, body[:200], expect))
        if remote.stop() != 0:
            fail("susp web --allow-remote did not exit 0 on SIGINT")
        server.stop()
        print("ok")
    finally:
        cleanup()
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
