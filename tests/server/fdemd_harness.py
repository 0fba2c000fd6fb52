"""Starts and talks to a real fdemd for the integration tests.

Every answer to Daemon.request (and read_sse's status) is checked against api/openapi.yaml
(CONTRACT below): its path, method and status must be documented, its media type too, and a
JSON body must match the documented schema (python3-yaml, python3-jsonschema)."""
import atexit
import http.client
import json
import os
import pathlib
import signal
import socket
import subprocess
import tempfile
import threading
import time
import urllib.parse

HERE = os.path.dirname(os.path.abspath(__file__))


def scene(end_time=None, **run):
    """The tiny injection scene, optionally with a longer end time."""
    with open(os.path.join(HERE, "tiny_injection.json")) as f:
        s = json.load(f)
    if end_time is not None:
        s["run"]["end_time"] = end_time
    s["run"].update(run)
    return s


_started = []


@atexit.register
def _kill_leftovers():
    """A test that raised before stopping its daemon must not leave it running."""
    for p in _started:
        if p.poll() is None:
            p.kill()
            p.wait()


class Daemon:
    def __init__(self, binary, data_dir=None, args=(), env=None):
        self.binary = binary
        self.data_dir = data_dir or tempfile.mkdtemp(prefix="fdemd-test-")
        self.args = list(args)
        self.env = env
        self.proc = None
        self.url = None
        self.log_path = os.path.join(self.data_dir, "test-daemon.log")

    def start(self, timeout=20):
        url_file = os.path.join(self.data_dir, "fdemd.url")
        if os.path.exists(url_file):
            os.unlink(url_file)
        log = open(self.log_path, "a")
        env = dict(os.environ)
        if self.env:
            env.update(self.env)
        self.proc = subprocess.Popen([self.binary, "--listen", "127.0.0.1:0", "--data-dir", self.data_dir] + self.args,
                                     stdout=log, stderr=log, env=env)
        _started.append(self.proc)  # killed at exit if a test dies before stopping it
        deadline = time.time() + timeout
        while time.time() < deadline:
            if os.path.exists(url_file):
                self.url = open(url_file).read().strip()
                parsed = urllib.parse.urlparse(self.url)
                self.host, self.port = parsed.hostname, parsed.port
                return self
            if self.proc.poll() is not None:
                raise RuntimeError("fdemd exited with %s:\n%s" % (self.proc.returncode, self.log()))
            time.sleep(0.05)
        raise RuntimeError("fdemd did not start:\n" + self.log())

    def log(self):
        try:
            return open(self.log_path).read()
        except OSError:
            return ""

    def stop(self, sig=signal.SIGTERM, timeout=60):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(sig)
            self.proc.wait(timeout)
        rc = self.proc.returncode if self.proc else None
        self.proc = None
        # Under ASan/UBSan/TSan a report in the daemon's log fails the test.
        for marker in ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:", "WARNING: ThreadSanitizer"):
            if marker in self.log():
                raise AssertionError("sanitizer report in %s:\n%s" % (self.log_path, self.log()[-6000:]))
        return rc

    def request(self, method, path, body=None, headers=None, timeout=30, undocumented=False):
        """One exchange; (status, lower-case headers, parsed JSON body or None, raw body).
        The answer is checked against api/openapi.yaml unless undocumented (a deliberate probe
        of what the API does not have: unknown paths, methods, traversal attempts)."""
        conn = http.client.HTTPConnection(self.host, self.port, timeout=timeout)
        h = dict(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        elif isinstance(body, str):
            body = body.encode()
        conn.request(method, path, body=body, headers=h)
        r = conn.getresponse()
        data = r.read()
        conn.close()
        doc = None
        ctype = r.getheader("Content-Type", "")
        if "json" in ctype and data:
            doc = json.loads(data)
        if not undocumented:
            CONTRACT.check(method, path, r.status, ctype, data, doc)
        return r.status, dict((k.lower(), v) for k, v in r.getheaders()), doc, data

    def submit(self, s, headers=None):
        status, hdr, doc, _ = self.request("POST", "/api/v1/jobs", s, headers)
        if status != 201:
            raise RuntimeError("submit: %s %s" % (status, doc))
        return doc["jobID"]

    def job(self, job_id, headers=None):
        return self.request("GET", "/api/v1/jobs/" + job_id, headers=headers)[2]

    def wait(self, job_id, states=("successful", "failed", "dismissed"), timeout=120):
        deadline = time.time() + timeout
        while time.time() < deadline:
            j = self.job(job_id)
            if j and j["status"] in states:
                return j
            time.sleep(0.1)
        raise RuntimeError("job %s not in %s after %s s: %s" % (job_id, states, timeout, j))


def read_sse(daemon, job_id, last_event_id=None, timeout=120, stop_after=None):
    """Reads a job's event stream to its end; returns (status, [(id, event, data)])."""
    conn = http.client.HTTPConnection(daemon.host, daemon.port, timeout=timeout)
    headers = {"Accept": "text/event-stream"}
    if last_event_id is not None:
        headers["Last-Event-ID"] = str(last_event_id)
    conn.request("GET", "/api/v1/jobs/%s/stream" % job_id, headers=headers)
    r = conn.getresponse()
    ctype = r.getheader("Content-Type", "")
    events = []
    if r.status != 200:
        data = r.read()
        conn.close()
        doc = json.loads(data) if "json" in ctype and data else None
        CONTRACT.check("GET", "/api/v1/jobs/%s/stream" % job_id, r.status, ctype, data, doc)
        return r.status, events
    CONTRACT.check("GET", "/api/v1/jobs/%s/stream" % job_id, r.status, ctype, b"(the stream)", None)
    cur = {}
    while True:
        line = r.readline()
        if not line:
            break
        line = line.decode().rstrip("\n")
        if line == "":
            if "event" in cur:
                events.append((int(cur["id"]), cur["event"], json.loads(cur["data"])))
                if stop_after and len(events) >= stop_after:
                    break
            cur = {}
        elif not line.startswith(":"):
            k, _, v = line.partition(": ")
            cur[k] = v
    conn.close()
    return r.status, events


def raw_exchange(daemon, data, timeout=10):
    """Sends raw bytes, returns what comes back before the server closes."""
    s = socket.create_connection((daemon.host, daemon.port), timeout=timeout)
    s.sendall(data)
    out = b""
    try:
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            out += chunk
    except socket.timeout:
        pass
    s.close()
    return out


API_DIR = os.path.join(HERE, "..", "..", "api")


def load_openapi():
    import yaml  # python3-yaml (deploy/install-deps.sh)
    with open(os.path.join(API_DIR, "openapi.yaml")) as f:
        return yaml.safe_load(f)


def _pointer_token(s):
    return s.replace("~", "~0").replace("/", "~1")


class Contract:
    """The daemon's answers against api/openapi.yaml.

    For an answer to METHOD PATH with status S: the operation is found by its path template
    (/api/v1/jobs/{jobId}: a {name} matches one segment, literal segments win), S must be one of
    its responses (or default), the Content-Type one of that response's media types, and a JSON
    body is validated (JSON Schema 2020-12) against that media type's schema, with $refs resolved
    in the document and to scene.schema.json beside it. Paths outside /api/v1 (the dashboard) are
    not part of the document. Every violation is printed at once and kept in `violations`."""

    def __init__(self):
        self._lock = threading.Lock()
        self._spec = None
        self._validators = {}
        self.violations = []
        self.checked = 0
        self.validated = 0

    def _load(self):
        if self._spec is not None:
            return
        try:
            import jsonschema  # python3-jsonschema (deploy/install-deps.sh)
        except ImportError:
            raise RuntimeError("the server tests check answers against api/openapi.yaml with python3-jsonschema; "
                               "install it (deploy/install-deps.sh)")
        self._jsonschema = jsonschema
        spec = load_openapi()
        with open(os.path.join(API_DIR, "scene.schema.json")) as f:
            scene_schema = json.load(f)
        self._base = pathlib.Path(API_DIR, "openapi.yaml").resolve().as_uri()
        docs = {self._base: spec, urllib.parse.urljoin(self._base, "scene.schema.json"): scene_schema}
        if "$id" in scene_schema:
            docs[scene_schema["$id"]] = scene_schema
        try:  # jsonschema >= 4.18
            from referencing import Registry, Resource
            from referencing.jsonschema import DRAFT202012
            self._registry = Registry().with_resources(
                (uri, Resource.from_contents(doc, default_specification=DRAFT202012)) for uri, doc in docs.items())
            self._resolver = None
        except ImportError:  # Debian 12's jsonschema 4.10
            self._registry = None
            self._resolver = jsonschema.RefResolver(self._base, spec, store=dict(docs))
        self._templates = []
        for template in spec["paths"]:
            segs = template.strip("/").split("/")
            literal = sum(1 for x in segs if not x.startswith("{"))
            self._templates.append((segs, literal, template))
        self._templates.sort(key=lambda t: -t[1])
        self._spec = spec

    def operation(self, path):
        """The path template of api/openapi.yaml that PATH (no query) answers to, or None."""
        self._load()
        segs = urllib.parse.urlsplit(path).path.strip("/").split("/")
        for tsegs, _, template in self._templates:
            if len(tsegs) == len(segs) and all(t.startswith("{") and s or t == s for t, s in zip(tsegs, segs)):
                return template
        return None

    def _validator(self, pointer):
        v = self._validators.get(pointer)
        if v is None:
            ref = {"$ref": self._base + "#" + urllib.parse.quote(pointer, safe="/~")}
            cls = self._jsonschema.Draft202012Validator
            v = cls(ref, registry=self._registry) if self._registry is not None else cls(ref, resolver=self._resolver)
            self._validators[pointer] = v
        return v

    def _fail(self, what):
        self.violations.append(what)
        print("FAIL: contract: %s" % what, flush=True)

    def check(self, method, path, status, ctype, data, doc):
        if not urllib.parse.urlsplit(path).path.startswith("/api/v1/"):
            return
        with self._lock:
            self._load()
            self.checked += 1
            what = "%s %s -> %s" % (method, path, status)
            template = self.operation(path)
            m = "get" if method == "HEAD" else method.lower()
            if template is None or m not in self._spec["paths"][template]:
                self._fail("%s: %s not documented in api/openapi.yaml" %
                           (what, "path" if template is None else "method %s of %s" % (method, template)))
                return
            responses = self._spec["paths"][template][m]["responses"]
            key = str(status) if str(status) in responses else "default" if "default" in responses else None
            if key is None:
                self._fail("%s: status %s not documented for %s %s (documented: %s)" %
                           (what, status, method, template, ", ".join(sorted(responses))))
                return
            pointer = "/paths/%s/%s/responses/%s" % (_pointer_token(template), m, key)
            resp = responses[key]
            if "$ref" in resp:  # #/components/responses/NAME
                pointer = resp["$ref"][1:]
                resp = self._spec
                for part in pointer.strip("/").split("/"):
                    resp = resp[part.replace("~1", "/").replace("~0", "~")]
            content = resp.get("content")
            if not data or method == "HEAD":
                return
            mtype = (ctype or "").split(";")[0].strip().lower()
            if not content or mtype not in content:
                self._fail("%s: Content-Type %r not documented (documented: %s)" %
                           (what, ctype, ", ".join(content or []) or "no body"))
                return
            if doc is None or "schema" not in content[mtype]:
                return
            pointer += "/content/%s/schema" % _pointer_token(mtype)
            errs = sorted(self._validator(pointer).iter_errors(doc), key=lambda e: list(e.absolute_path))
            self.validated += 1
            if errs:
                self._fail("%s: the %s body does not match %s:\n%s" % (
                    what, mtype, pointer, "\n".join("  at /%s: %s" % ("/".join(str(x) for x in e.absolute_path),
                                                                     e.message[:300]) for e in errs[:8])))


CONTRACT = Contract()
