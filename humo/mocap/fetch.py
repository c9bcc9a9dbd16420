"""Downloading CMU ASF/AMC files from a server in CMU's site layout:

    BASE/subjects/SS/SS.asf        the subject's skeleton
    BASE/subjects/SS/SS_TT.amc     trial TT

into ``OUT/SS/SS.asf`` and ``OUT/SS/SS_TT.amc`` (the layout ``humo mocap index`` reads).

- **Trials.** Given explicitly, or discovered by probing TT = 01, 02, ... until
  ``max_missing`` consecutive trials are absent (HTTP 404).
- **Resume.** A download goes to ``NAME.part`` first and is renamed when complete.  A rerun
  skips files the manifest (``OUT/.humo-fetch.json``) lists with a matching size and sha256,
  continues a ``.part`` with an HTTP Range request when the server honours it (and starts the
  file over when it does not), and downloads again a file whose bytes no longer match.
- **Checksums.** Every file's sha256 is recorded in the manifest; when the server publishes
  ``subjects/SS/SHA256SUMS`` (``sha256  name`` lines) each file is checked against it, and a
  mismatch is an error that leaves nothing behind.  The Content-Length is checked too, and
  each ASF must parse.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from humo.errors import MocapError

log = logging.getLogger(__name__)

DEFAULT_BASE_URL = "http://mocap.cs.cmu.edu"
MANIFEST = ".humo-fetch.json"
_CHUNK = 1 << 16


@dataclass
class FetchReport:
    downloaded: list[str] = field(default_factory=list)   # relative paths fetched this run
    resumed: list[str] = field(default_factory=list)      # of those, continued from a .part
    verified: list[str] = field(default_factory=list)     # already present and intact
    trials: dict[str, list[str]] = field(default_factory=dict)  # subject -> trial numbers

    def summary(self) -> str:
        n = sum(len(t) for t in self.trials.values())
        return (f"{len(self.trials)} subject(s), {n} trial(s): {len(self.downloaded)} downloaded"
                f" ({len(self.resumed)} resumed), {len(self.verified)} already present and verified")


def subject_id(s: str | int) -> str:
    """'2' -> '02'; CMU numbers subjects 01..144."""
    s = str(s).strip()
    if not s.isdigit() or int(s) <= 0:
        raise MocapError(f"subject must be a positive number such as 02, got {s!r}")
    return f"{int(s):02d}"


def fetch(subjects: Sequence[str | int], out: str | Path, *, base_url: str = DEFAULT_BASE_URL,
          trials: Sequence[int] | None = None, max_missing: int = 3, max_trials: int = 99,
          timeout: float = 30.0, retries: int = 3, progress=None) -> FetchReport:
    """Download the ASF and AMC files of ``subjects`` into ``out``.  See the module doc."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = base_url.rstrip("/")
    manifest = _read_manifest(out)
    report = FetchReport()
    subs = [subject_id(s) for s in subjects]
    if not subs:
        raise MocapError("no subjects given (e.g. --subjects 02 14 16)")
    client = _Client(timeout, retries)
    done_files = 0
    for ss in subs:
        folder = f"{base}/subjects/{ss}"
        sums = client.checksums(f"{folder}/SHA256SUMS")
        asf_rel = f"{ss}/{ss}.asf"
        got = _get_file(client, f"{folder}/{ss}.asf", out, asf_rel, manifest, sums, report)
        if got is None:
            raise MocapError(f"subject {ss}: {folder}/{ss}.asf not found (HTTP 404); is the subject number right "
                             f"and the base URL {base} in CMU's layout (subjects/SS/SS.asf)?")
        _check_asf(out / asf_rel)
        found = []
        if trials:
            want = [int(t) for t in trials]
            for t in want:
                tt = f"{t:02d}"
                if _get_file(client, f"{folder}/{ss}_{tt}.amc", out, f"{ss}/{ss}_{tt}.amc", manifest, sums, report) is None:
                    raise MocapError(f"subject {ss} trial {tt}: {folder}/{ss}_{tt}.amc not found (HTTP 404)")
                found.append(tt)
                done_files += 1
                if progress is not None:
                    progress.update(done_files, len(subs) * len(want), f"{ss}_{tt}.amc")
        else:
            missing = 0
            for t in range(1, max_trials + 1):
                tt = f"{t:02d}"
                res = _get_file(client, f"{folder}/{ss}_{tt}.amc", out, f"{ss}/{ss}_{tt}.amc", manifest, sums, report)
                if res is None:
                    missing += 1
                    if missing >= max_missing:
                        break
                    continue
                missing = 0
                found.append(tt)
                done_files += 1
                if progress is not None:
                    progress.update(subs.index(ss) + 1, len(subs), f"{ss}_{tt}.amc")
        if not found:
            log.warning("subject %s: no trials found under %s", ss, folder)
        report.trials[ss] = found
        _write_manifest(out, manifest, base)
    return report


# ------------------------------------------------------------------------------------------
class _Client:
    def __init__(self, timeout: float, retries: int):
        self.timeout = timeout
        self.retries = retries

    def open(self, url: str, headers: dict | None = None):
        """urlopen with retries on transient errors; returns the response, or None on 404."""
        req = urllib.request.Request(url, headers={"User-Agent": "humo-mocap-fetch/1", **(headers or {})})
        delay = 0.5
        for attempt in range(self.retries + 1):
            try:
                return urllib.request.urlopen(req, timeout=self.timeout)
            except urllib.error.HTTPError as exc:
                if exc.code == 404:
                    return None
                if exc.code == 416:
                    return exc  # the caller restarts without a Range
                if exc.code < 500 or attempt == self.retries:
                    raise MocapError(f"{url}: HTTP {exc.code} {exc.reason}") from None
            except (urllib.error.URLError, TimeoutError, ConnectionError, OSError) as exc:
                if attempt == self.retries:
                    reason = getattr(exc, "reason", exc)
                    raise MocapError(f"{url}: cannot download ({reason})") from None
            time.sleep(delay)
            delay *= 2
        raise AssertionError("unreachable")

    def checksums(self, url: str) -> dict[str, str]:
        resp = self.open(url)
        if resp is None or getattr(resp, "code", 200) >= 400:
            return {}
        with resp:
            text = resp.read().decode("utf-8", errors="replace")
        sums = {}
        for line in text.splitlines():
            tok = line.split()
            if len(tok) == 2 and len(tok[0]) == 64:
                sums[tok[1].lstrip("*")] = tok[0].lower()
        return sums


def _get_file(client: _Client, url: str, out: Path, rel: str, manifest: dict, sums: dict,
              report: FetchReport) -> str | None:
    """Make ``out/rel`` a verified copy of ``url``; None when the server has no such file."""
    dest = out / rel
    name = Path(rel).name
    entry = manifest.get(rel)
    if dest.is_file() and entry and dest.stat().st_size == entry.get("size") and _sha256(dest) == entry.get("sha256") \
            and (name not in sums or sums[name] == entry["sha256"]):
        report.verified.append(rel)
        return rel
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = dest.with_name(dest.name + ".part")
    have = part.stat().st_size if part.is_file() else 0
    resp = client.open(url, {"Range": f"bytes={have}-"} if have else None)
    if resp is None:
        if part.exists():
            part.unlink()
        return None
    resumed = False
    if getattr(resp, "code", 200) == 416:  # the part is complete or bigger than the file
        resp.close()
        have = 0
        resp = client.open(url)
        if resp is None:
            return None
    with resp:
        status = getattr(resp, "status", 200)
        if status == 206 and have:
            mode, resumed = "ab", True
        else:
            mode, have = "wb", 0
        length = resp.headers.get("Content-Length")
        expected = int(length) + have if length is not None and length.isdigit() else None
        with open(part, mode) as fh:
            while True:
                chunk = resp.read(_CHUNK)
                if not chunk:
                    break
                fh.write(chunk)
    size = part.stat().st_size
    if expected is not None and size != expected:
        raise MocapError(f"{url}: download incomplete ({size} of {expected} bytes); run the command again to resume")
    digest = _sha256(part)
    if name in sums and sums[name] != digest:
        part.unlink()
        raise MocapError(f"{url}: checksum mismatch (sha256 {digest[:12]}..., the server's SHA256SUMS says "
                         f"{sums[name][:12]}...); nothing kept")
    os.replace(part, dest)
    manifest[rel] = {"url": url, "size": size, "sha256": digest}
    report.downloaded.append(rel)
    if resumed:
        report.resumed.append(rel)
    return rel


def _check_asf(path: Path) -> None:
    from humo.mocap.asfamc import read_asf

    read_asf(path)  # raises MocapError naming the file and line


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _read_manifest(out: Path) -> dict:
    p = out / MANIFEST
    if not p.is_file():
        return {}
    try:
        data = json.loads(p.read_text())
        files = data.get("files", {})
        return dict(files) if isinstance(files, dict) else {}
    except (json.JSONDecodeError, OSError, AttributeError):
        log.warning("%s is unreadable; every file will be checked again", p)
        return {}


def _write_manifest(out: Path, files: dict, base: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=".humo-fetch.", dir=out)
    with os.fdopen(fd, "w") as fh:
        json.dump({"base_url": base, "files": files}, fh, indent=1, sort_keys=True)
    os.replace(tmp, out / MANIFEST)
