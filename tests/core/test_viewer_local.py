"""Local by default: every rerun viewer the toolkit starts (spawn=, screenshots) listens on 127.0.0.1 only,
checked on the listening sockets of a real viewer process."""

from __future__ import annotations


import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tests.processes import children_listening, kill_tree, listening


def small_rrd(path):
    import rerun as rr

    rec = rr.RecordingStream("tgt_test", recording_id="viewer-local")
    rec.save(str(path))
    for f in range(3):
        rec.set_time("frame", sequence=f)
        rec.log("points", rr.Points3D(np.full((2, 3), float(f))))
    rec.flush()
    rec.disconnect()
    return path


def test_open_viewer_listens_on_loopback_only(tmp_path):
    from tgt_dataset.qa.viewer import ViewerStartError, open_viewer

    rrd = small_rrd(tmp_path / "r.rrd")
    try:
        v = open_viewer(rrd, headless=True)  # the default bind
    except ViewerStartError as e:
        pytest.skip(f"the rerun viewer cannot start here: {e}")
    try:
        socks = listening(v.pid)
        assert ("127.0.0.1", v.port) in socks, socks
        assert {ip for ip, _ in socks} == {"127.0.0.1"}, socks
        assert v.address == f"127.0.0.1:{v.port}"
    finally:
        kill_tree(v.pid)


def test_a_busy_port_and_a_bad_bind_are_refused_before_starting(tmp_path):
    import socket

    from tgt_dataset.qa.viewer import open_viewer

    rrd = small_rrd(tmp_path / "r.rrd")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        with pytest.raises(TgtError, match=rf"port {s.getsockname()[1]} on 127.0.0.1 is in use.*port=0"):
            open_viewer(rrd, port=s.getsockname()[1], headless=True)
    with pytest.raises(TgtError, match="bind='everywhere' is not an IP address"):
        open_viewer(rrd, bind="everywhere", headless=True)


def test_command_lines_always_bind(tmp_path):
    from tgt_dataset.qa.viewer import screenshot_command, viewer_command

    cmd = viewer_command("rerun", "127.0.0.1", 9876, "x.rrd")
    assert cmd[:5] == ["rerun", "--bind", "127.0.0.1", "--port", "9876"]
    shot = screenshot_command("rerun", "x.rrd", "y.png", "800x600")
    assert shot[1:3] == ["--bind", "127.0.0.1"] and int(shot[4]) > 0 and "--screenshot-to" in shot


@pytest.mark.slow
def test_screenshot_viewer_listens_on_loopback_only(tmp_path):
    """The viewer a screenshot runs serves gRPC while it renders: its sockets, watched while it runs."""
    import library_build.qa as lqa

    rrd = small_rrd(tmp_path / "r.rrd")
    with children_listening() as seen:
        ok = lqa.screenshot(rrd, tmp_path / "r.png", "400x300")
    if not ok:
        pytest.skip("the rerun viewer cannot render here (no Vulkan/GL driver)")
    assert seen, "the screenshot viewer was never seen listening"
    assert {ip for ip, _ in seen} == {"127.0.0.1"}, seen
