"""Starts and talks to a real fdemd for the integration tests (stdlib only)."""
import http.client
import json
import os
import signal
import socket
import subprocess
import tempfile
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

    def request(self, method, path, body=None, headers=None, timeout=30):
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
    events = []
    if r.status != 200:
        r.read()
        conn.close()
        return r.status, events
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


def load_openapi():
    import yaml  # python3-yaml (deploy/install-deps.sh)
    with open(os.path.join(HERE, "..", "..", "api", "openapi.yaml")) as f:
        return yaml.safe_load(f)


def schema_errors(value, schema, spec, where="$"):
    """Checks a response against an OpenAPI schema (the subset api/openapi.yaml uses)."""
    if "$ref" in schema:
        ref = schema["$ref"]
        if not ref.startswith("#/"):
            return []
        node = spec
        for part in ref[2:].split("/"):
            node = node[part]
        return schema_errors(value, node, spec, where)
    if value is None:
        return [] if schema.get("nullable") else ["%s: null" % where]
    errs = []
    t = schema.get("type")
    types = {"object": dict, "array": list, "string": str, "boolean": bool, "integer": int, "number": (int, float)}
    if t and not isinstance(value, types[t]) or (t in ("integer", "number") and isinstance(value, bool)):
        return ["%s: %r is not %s" % (where, value, t)]
    if t == "integer" and isinstance(value, float) and value != int(value):
        return ["%s: %r is not an integer" % (where, value)]
    if "enum" in schema and value not in schema["enum"]:
        errs.append("%s: %r not in %s" % (where, value, schema["enum"]))
    if isinstance(value, dict):
        for k in schema.get("required", []):
            if k not in value:
                errs.append("%s: missing %s" % (where, k))
        for k, sub in schema.get("properties", {}).items():
            if k in value:
                errs += schema_errors(value[k], sub, spec, where + "." + k)
    if isinstance(value, list) and "items" in schema:
        for i, v in enumerate(value):
            errs += schema_errors(v, schema["items"], spec, "%s[%d]" % (where, i))
    return errs


def response_schema(spec, path, method, status):
    resp = spec["paths"][path][method]["responses"][str(status)]
    if "$ref" in resp:
        resp = spec["components"]["responses"][resp["$ref"].split("/")[-1]]
    content = resp.get("content", {})
    for ctype in ("application/json", "application/problem+json"):
        if ctype in content:
            return content[ctype]["schema"]
    return None
