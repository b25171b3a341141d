"""A client of granserve's REST API (docs/api.md).

Server(url) opens the connection; server.session(...) creates a session
(or session(id) takes an existing one); a Session runs, waits, downloads its
series (every sample, in the one column schema: t, cycle, ..., left_light,
left_heavy, right_light, right_heavy, ...), analyses, and writes snapshots
and movies. Sweeps and phase diagrams are jobs the server runs; their
objects wait for them. Every error the server answers is raised as ApiError
with the server's message and the field it names.
"""

from __future__ import annotations

import csv
import io
import os
import time
from typing import Any, Dict, Iterable, List, Optional, Union

import requests

try:  # pandas is optional: without it tables are lists of dicts
    import pandas as _pd
except ImportError:  # pragma: no cover - exercised where pandas is missing
    _pd = None

# The longest a single waiting call asks the server to wait (it allows 3600 s).
_WAIT_CHUNK_SECONDS = 600.0
# How often jobs without a waiting call (sweeps, phase diagrams) are polled.
_POLL_SECONDS = 0.25


class ApiError(Exception):
    """An error answer of granserve: HTTP `status`, its `message`, the request
    `field` it names (or None) and its `code`."""

    def __init__(self, status: int, message: str, field: Optional[str] = None,
                 code: Optional[str] = None):
        super().__init__(f"{status}: {message}" + (f" (field {field})" if field else ""))
        self.status = status
        self.message = message
        self.field = field
        self.code = code


def _nested(dotted: Dict[str, Any]) -> Dict[str, Any]:
    """{"drive.frequency": 50} -> {"drive": {"frequency": 50}} (a JSON merge
    patch of the config). A key naming a list element ("species.1.mass")
    cannot be a merge patch: the server's `set` of sweeps takes those."""
    out: Dict[str, Any] = {}
    for key, value in dotted.items():
        parts = key.split(".")
        if any(p.isdigit() for p in parts):
            raise ValueError(f"set: {key!r} names a list element; pass config= with the "
                             "whole list (a merge patch replaces lists)")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ValueError(f"set: {key!r} conflicts with another key")
        node[parts[-1]] = value
    return out


def _merge(a: Dict[str, Any], b: Dict[str, Any]) -> Dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _number(text: str) -> Union[int, float, None]:
    if text == "":
        return None
    try:
        return int(text)
    except ValueError:
        return float(text)


def _table(text: str, as_frame: bool):
    """A CSV text (granserve's; '#' lines are a page's note) as a DataFrame
    or a list of dicts with numbers."""
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    if as_frame and _pd is not None:
        return _pd.read_csv(io.StringIO("\n".join(lines) + "\n"))
    rows = csv.DictReader(lines)
    return [{k: _number(v) if _looks_numeric(v) else v for k, v in row.items()} for row in rows]


def _looks_numeric(v: str) -> bool:
    try:
        float(v)
        return True
    except ValueError:
        return v == ""


class Server:
    """A granserve at `url` (default http://127.0.0.1:8080). `token`: the
    one granserve prints off loopback (or --token-file's)."""

    def __init__(self, url: str = "http://127.0.0.1:8080", token: Optional[str] = None,
                 timeout: float = 60.0):
        self.url = url.rstrip("/")
        self.timeout = timeout
        self._http = requests.Session()
        self._http.headers["Accept"] = "application/json"
        if token:
            self._http.headers["Authorization"] = f"Bearer {token}"

    # -- transport -----------------------------------------------------------
    def request(self, method: str, path: str, body: Any = None, params: Any = None,
                timeout: Optional[float] = None, stream: bool = False,
                ok: Iterable[int] = ()) -> requests.Response:
        """One call; an answer >= 400 (other than those in `ok`) raises ApiError."""
        kwargs: Dict[str, Any] = {"params": params, "stream": stream,
                                  "timeout": timeout or self.timeout}
        if body is not None:
            kwargs["json"] = body
        elif method in ("POST", "PUT", "PATCH"):
            kwargs["json"] = {}
        res = self._http.request(method, self.url + path, **kwargs)
        if res.status_code >= 400 and res.status_code not in ok:
            try:
                err = res.json().get("error", {})
            except ValueError:
                err = {"message": res.text[:300]}
            raise ApiError(res.status_code, err.get("message", res.reason), err.get("field"),
                           err.get("code"))
        return res

    def json(self, method: str, path: str, body: Any = None, params: Any = None,
             timeout: Optional[float] = None) -> Any:
        res = self.request(method, path, body, params, timeout)
        return res.json() if res.content else None

    # -- the server ----------------------------------------------------------
    def health(self) -> Dict[str, Any]:
        return self.json("GET", "/api/health")

    def presets(self) -> List[Dict[str, Any]]:
        return self.json("GET", "/api/presets")["presets"]

    def sessions(self) -> List["Session"]:
        return [Session(self, s["id"]) for s in self.json("GET", "/api/sessions")["sessions"]]

    def session(self, id: Optional[str] = None, *, preset: Optional[str] = None,
                seed: Optional[int] = None, set: Optional[Dict[str, Any]] = None,
                config: Optional[Dict[str, Any]] = None, model: Optional[str] = None,
                sample_every: Optional[float] = None, averages: Optional[str] = None,
                state: Optional[Dict[str, Any]] = None) -> "Session":
        """session("s1") is an existing session; otherwise a new one from
        `preset` with `config` (a merge patch) and `set` (dotted keys, e.g.
        {"drive.frequency": 50}) merged in, or restored from a saved `state`."""
        if id is not None:
            return Session(self, id)
        body: Dict[str, Any] = {}
        if state is not None:
            body["state"] = state
        for key, value in (("model", model), ("preset", preset), ("seed", seed),
                           ("sample_every", sample_every), ("averages", averages)):
            if value is not None:
                body[key] = value
        patch = _merge(config or {}, _nested(set or {}))
        if patch:
            body["config"] = patch
        created = self.json("POST", "/api/sessions", body)
        session = Session(self, created["id"])
        if created.get("state") == "building":
            session.wait_built()
        return session

    def sweep(self, *, preset: Optional[str] = None, config: Optional[Dict[str, Any]] = None,
              set: Optional[Dict[str, Any]] = None, axes: Iterable[str] = (),
              seeds: Optional[Iterable[int]] = None, cycles: Optional[float] = None,
              time: Optional[float] = None, events: Optional[int] = None,
              jobs: Optional[int] = None, wait: bool = True) -> "Sweep":
        """A sweep as gransim sweep runs it (docs/sweeps.md); with `wait`, it
        returns once every point is done."""
        body: Dict[str, Any] = {"axes": list(axes)}
        for key, value in (("preset", preset), ("config", config), ("set", set),
                           ("cycles", cycles), ("time", time), ("events", events),
                           ("jobs", jobs)):
            if value is not None:
                body[key] = value
        if seeds is not None:
            body["seeds"] = list(seeds)
        sweep = Sweep(self, self.json("POST", "/api/sweeps", body)["id"])
        if wait:
            sweep.wait()
        return sweep

    def phase_diagram(self, *, preset: Optional[str] = None,
                      config: Optional[Dict[str, Any]] = None, wait: bool = True
                      ) -> "PhaseDiagram":
        """A mean-field phase diagram (docs/mean-field.md); with `wait`, it
        returns once the result is in."""
        body: Dict[str, Any] = {}
        if preset is not None:
            body["preset"] = preset
        if config is not None:
            body["config"] = config
        job = PhaseDiagram(self, self.json("POST", "/api/phase-diagrams", body)["id"])
        if wait:
            job.wait()
        return job


class _Resource:
    """What the server keeps under `_base`/ID: a session or a job."""

    _base = ""

    def __init__(self, server: Server, id: str):
        self.server = server
        self.id = id
        self._path = f"{self._base}/{requests.utils.quote(id, safe='')}"

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.id!r})"

    def status(self) -> Dict[str, Any]:
        return self.server.json("GET", self._path)

    def delete(self) -> None:
        self.server.request("DELETE", self._path)


class Session(_Resource):
    """One session of the server: `id` as the server named it."""

    _base = "/api/sessions"

    def config(self) -> Dict[str, Any]:
        """The resolved config (every key, defaults included)."""
        return self.server.json("GET", self._path + "/config")["config"]

    def change(self, set: Optional[Dict[str, Any]] = None,
               config: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
        """PATCH the config (live keys while it runs): dotted `set` or a patch."""
        return self.server.json("PATCH", self._path + "/config",
                                _merge(config or {}, _nested(set or {})))

    def run(self, cycles: Optional[float] = None, wait: bool = True,
            timeout: Optional[float] = None) -> Dict[str, Any]:
        """Runs `cycles` more (None: until paused or, for a paused run, its
        rest). With `wait` it returns the status once the run ended; a run
        longer than `timeout` seconds (None: no bound) raises TimeoutError."""
        body: Dict[str, Any] = {"cycles": cycles}
        if not wait:
            return self.server.json("POST", self._path + "/run", body)
        deadline = None if timeout is None else time.monotonic() + timeout
        body.update(wait=True, timeout=self._chunk(deadline))
        res = self.server.request("POST", self._path + "/run", body,
                                  timeout=body["timeout"] + self.server.timeout)
        return self._wait_on(res, deadline)

    def wait(self, timeout: Optional[float] = None) -> Dict[str, Any]:
        """Waits until the session no longer runs; its status."""
        deadline = None if timeout is None else time.monotonic() + timeout
        chunk = self._chunk(deadline)
        res = self.server.request("POST", self._path + "/wait", {"timeout": chunk},
                                  timeout=chunk + self.server.timeout)
        return self._wait_on(res, deadline)

    def _chunk(self, deadline: Optional[float]) -> float:
        if deadline is None:
            return _WAIT_CHUNK_SECONDS
        return max(0.001, min(_WAIT_CHUNK_SECONDS, deadline - time.monotonic()))

    def _wait_on(self, res: requests.Response, deadline: Optional[float]) -> Dict[str, Any]:
        while res.status_code == 202:
            if deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError(f"session {self.id} still runs: {res.json().get('progress')}")
            chunk = self._chunk(deadline)
            res = self.server.request("POST", self._path + "/wait", {"timeout": chunk},
                                      timeout=chunk + self.server.timeout)
        status = res.json()
        if status.get("state") == "failed":
            raise ApiError(409, f"session {self.id} failed: {status.get('error')}", None, "failed")
        return status

    def wait_built(self) -> Dict[str, Any]:
        while (status := self.status())["state"] == "building":
            time.sleep(_POLL_SECONDS)
        if status["state"] == "failed":
            raise ApiError(400, f"session {self.id} could not be built: {status.get('error')}")
        return status

    def pause(self) -> Dict[str, Any]:
        return self.server.json("POST", self._path + "/pause")

    def reset(self) -> Dict[str, Any]:
        return self.server.json("POST", self._path + "/reset")

    def occupation(self, since: int = 0, every: int = 1, as_frame: bool = True):
        """Every sample from `since` (one in `every`), in the one column
        schema: a pandas DataFrame, or a list of dicts without pandas (or
        with as_frame=False). Counts and cycles are integers."""
        res = self.server.request("GET", self._path + "/occupation",
                                  params={"format": "csv", "since": since, "every": every},
                                  stream=True, timeout=self.server.timeout)
        res.encoding = "utf-8"
        return _table(res.text, as_frame)

    def analysis(self, name: str, **params: Any) -> Dict[str, Any]:
        """GET .../analysis/NAME with its parameters (docs/api.md), e.g.
        analysis("residence", threshold=0.8)."""
        return self.server.json("GET", f"{self._path}/analysis/{name}", params=params or None,
                                timeout=max(self.server.timeout, 300.0))

    def observables(self) -> Dict[str, Any]:
        return self.server.json("GET", self._path + "/observables")

    def state(self, samples: bool = True) -> Dict[str, Any]:
        """The whole state document (restore it with server.session(state=...))."""
        return self.server.json("GET", self._path + "/state",
                                params={"samples": "true" if samples else "false"})

    def snapshot(self, path: Union[str, os.PathLike], width: int = 800,
                 height: Optional[int] = 600, caption: bool = False,
                 cycle: Optional[float] = None, crop: bool = False) -> str:
        """Writes the disks and barrier as a PNG to `path`; returns it.

        `cycle`: the state at that cycle of the stored run (replayed by the
        server from its checkpoints) instead of now. `crop`: the view ends
        above the bed (the highest grain or the barrier); with height=None
        the server fits the height to it."""
        params: Dict[str, Any] = {"width": width, "caption": int(caption)}
        if height is not None:
            params["height"] = height
        if cycle is not None:
            params["cycle"] = cycle
        if crop:
            params["crop"] = "bed"
        res = self.server.request("GET", self._path + "/snapshot.png", params=params)
        return _write(path, res.content)

    def movie(self, path: Union[str, os.PathLike], **params: Any) -> str:
        """Writes a movie of the run (from, to, every, fps, width, height,
        caption, format: docs/api.md) to `path`; returns it."""
        if "caption" in params:
            params["caption"] = int(bool(params["caption"]))
        res = self.server.request("GET", self._path + "/movie", params=params or None,
                                  timeout=max(self.server.timeout, 700.0))
        return _write(path, res.content)

    def trajectory(self, path: Union[str, os.PathLike], **params: Any) -> str:
        """Writes frames of the run (from, to, every: cycles) in extended XYZ
        to `path` (ase.io.read(path, index=":") reads them); returns it."""
        res = self.server.request("GET", self._path + "/trajectory", params=params or None,
                                  stream=True, timeout=max(self.server.timeout, 700.0))
        with open(path, "wb") as f:
            for block in res.iter_content(1 << 20):  # streamed: a trajectory may be GBs
                f.write(block)
        return os.fspath(path)


class _Job(_Resource):
    """A job the server runs (a sweep, a phase diagram), polled until done."""

    def wait(self, timeout: Optional[float] = None) -> Dict[str, Any]:
        """Polls until the job is no longer queued or running; its status.
        A failed job raises ApiError with its error."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while (status := self.status())["state"] in ("queued", "running"):
            if deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError(f"{self!r} still {status['state']}: {status.get('progress')}")
            time.sleep(_POLL_SECONDS)
        if status["state"] == "failed":
            raise ApiError(409, f"{self!r} failed: {status.get('error')}", None, "failed")
        return status


class Sweep(_Job):
    """A sweep of the server (POST /api/sweeps)."""

    _base = "/api/sweeps"

    def points(self, as_frame: bool = True):
        """One row per point (gransim sweep's points.csv): its values, seed,
        status and record, regime included."""
        res = self.server.request("GET", self._path, params={"format": "csv"})
        return _table(res.text, as_frame)


class PhaseDiagram(_Job):
    """A mean-field phase-diagram job of the server (POST /api/phase-diagrams)."""

    _base = "/api/phase-diagrams"

    def result(self) -> Dict[str, Any]:
        """The document gransim phase writes (x, R_MF, grid, transitions, ...)."""
        status = self.wait()
        return status["result"]


def _write(path: Union[str, os.PathLike], data: bytes) -> str:
    with open(path, "wb") as f:
        f.write(data)
    return os.fspath(path)
