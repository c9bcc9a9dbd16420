"""``humo mocap fetch`` against a real HTTP server on 127.0.0.1 serving a folder in CMU's site
layout (subjects/SS/SS.asf, subjects/SS/SS_TT.amc): discovery, resume, checksums."""
from __future__ import annotations

import hashlib
import http.server
import json
import os
import threading
from functools import partial

import pytest
from mocap_helpers import TINY_ASF, tiny_amc

from humo.cli.main import main
from humo.errors import MocapError
from humo.mocap import fetch


class Handler(http.server.SimpleHTTPRequestHandler):
    """The standard file server, plus byte ranges when the server is told to honour them."""

    ranges = True
    log: list = []

    def log_message(self, *args):  # keep the test output clean
        pass

    def send_head(self):
        Handler.log.append((self.command, self.path, self.headers.get("Range")))
        rng = self.headers.get("Range")
        path = self.translate_path(self.path)
        if not (self.ranges and rng and os.path.isfile(path)):
            return super().send_head()
        start = int(rng.split("=")[1].split("-")[0])
        size = os.path.getsize(path)
        if start >= size:
            self.send_error(416)
            return None
        f = open(path, "rb")
        f.seek(start)
        self.send_response(206)
        self.send_header("Content-Type", "application/octet-stream")
        self.send_header("Content-Range", f"bytes {start}-{size - 1}/{size}")
        self.send_header("Content-Length", str(size - start))
        self.end_headers()
        return f


@pytest.fixture
def server(tmp_path):
    site = tmp_path / "site"
    sub = site / "subjects" / "07"
    sub.mkdir(parents=True)
    (sub / "07.asf").write_text(TINY_ASF)
    (sub / "07_01.amc").write_text(tiny_amc(40))
    (sub / "07_02.amc").write_text(tiny_amc(25))
    (sub / "07_04.amc").write_text(tiny_amc(5))  # after one gap: still found with max_missing 3
    Handler.log = []
    Handler.ranges = True
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), partial(Handler, directory=str(site)))
    t = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}", site
    httpd.shutdown()
    httpd.server_close()


def _gets(path_end):
    return [p for c, p, _ in Handler.log if c == "GET" and p.endswith(path_end)]


def test_discovers_trials_and_verifies_on_rerun(server, tmp_path):
    url, site = server
    out = tmp_path / "cmu"
    rep = fetch.fetch(["7"], out, base_url=url)
    assert rep.trials == {"07": ["01", "02", "04"]}
    for f in ("07.asf", "07_01.amc", "07_02.amc", "07_04.amc"):
        assert (out / "07" / f).read_bytes() == (site / "subjects" / "07" / f).read_bytes()
    man = json.loads((out / fetch.MANIFEST).read_text())["files"]
    assert man["07/07_01.amc"]["sha256"] == hashlib.sha256((out / "07" / "07_01.amc").read_bytes()).hexdigest()
    Handler.log = []
    rep2 = fetch.fetch(["07"], out, base_url=url)
    assert rep2.downloaded == [] and len(rep2.verified) == 4
    assert _gets("07_01.amc") == []  # intact files are not fetched again
    # a file changed locally is fetched again
    (out / "07" / "07_02.amc").write_text("garbage")
    rep3 = fetch.fetch(["07"], out, base_url=url)
    assert rep3.downloaded == ["07/07_02.amc"]
    assert (out / "07" / "07_02.amc").read_text() == tiny_amc(25)
    # and the result is what humo indexes
    from humo.mocap import read_amc

    assert read_amc(out / "07" / "07_01.amc").n_frames == 40


def test_resumes_a_partial_download(server, tmp_path):
    url, site = server
    out = tmp_path / "cmu"
    (out / "07").mkdir(parents=True)
    full = (site / "subjects" / "07" / "07_01.amc").read_bytes()
    (out / "07" / "07_01.amc.part").write_bytes(full[:300])
    rep = fetch.fetch(["07"], out, base_url=url, trials=[1])
    assert rep.resumed == ["07/07_01.amc"]
    assert (out / "07" / "07_01.amc").read_bytes() == full
    assert not (out / "07" / "07_01.amc.part").exists()
    assert ("GET", "/subjects/07/07_01.amc", "bytes=300-") in Handler.log


def test_restarts_when_the_server_ignores_ranges(server, tmp_path):
    url, site = server
    Handler.ranges = False
    out = tmp_path / "cmu"
    (out / "07").mkdir(parents=True)
    (out / "07" / "07_02.amc.part").write_bytes(b"stale bytes")
    rep = fetch.fetch(["07"], out, base_url=url, trials=[2])
    assert rep.resumed == [] and "07/07_02.amc" in rep.downloaded
    assert (out / "07" / "07_02.amc").read_text() == tiny_amc(25)


def test_server_checksums(server, tmp_path):
    url, site = server
    sub = site / "subjects" / "07"
    good = {f: hashlib.sha256((sub / f).read_bytes()).hexdigest() for f in ("07.asf", "07_01.amc")}
    (sub / "SHA256SUMS").write_text("".join(f"{h}  {f}\n" for f, h in good.items()))
    rep = fetch.fetch(["07"], tmp_path / "a", base_url=url, trials=[1])
    assert "07/07_01.amc" in rep.downloaded
    (sub / "SHA256SUMS").write_text(f"{good['07.asf']}  07.asf\n{'0' * 64}  07_01.amc\n")
    with pytest.raises(MocapError, match="checksum mismatch"):
        fetch.fetch(["07"], tmp_path / "b", base_url=url, trials=[1])
    assert not (tmp_path / "b" / "07" / "07_01.amc").exists()
    assert not (tmp_path / "b" / "07" / "07_01.amc.part").exists()


def test_missing_subject_and_trial(server, tmp_path):
    url, _ = server
    with pytest.raises(MocapError, match="subject 08: .*08.asf not found"):
        fetch.fetch(["08"], tmp_path / "c", base_url=url)
    with pytest.raises(MocapError, match="trial 03"):
        fetch.fetch(["07"], tmp_path / "c", base_url=url, trials=[3])
    with pytest.raises(MocapError, match="positive number"):
        fetch.fetch(["x7"], tmp_path / "c", base_url=url)


def test_cli(server, tmp_path, capsys):
    url, _ = server
    rc = main(["-q", "mocap", "fetch", "--subjects", "07", "-o", str(tmp_path / "cli"), "--base-url", url])
    out = capsys.readouterr().out
    assert rc == 0 and "1 subject(s), 3 trial(s): 4 downloaded" in out and "07: 01, 02, 04" in out
    rc = main(["mocap", "fetch", "--subjects", "99", "-o", str(tmp_path / "cli"), "--base-url", url])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: subject 99") and err.count("\n") == 1
