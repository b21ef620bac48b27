"""Offscreen video on a CPU-only machine (MUJOCO_GL=egl), with the Fig. 6 markers."""

import subprocess

import numpy as np
import pytest

from qpforce import simulate, solvers
from qpforce.scenarios import make_scenario
from qpforce.sim.video import VideoConfig, VideoError

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


def _decode(path, width, height):
    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-i",
                          str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def test_squat_video_renders_frames_with_markers(tmp_path, model1):
    config = VideoConfig(width=320, height=240, fps=20)
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.5,
                   video=tmp_path / "squat.mp4", video_config=config)
    assert log.counters["video_frames"] in (10, 11)  # one every 1/20 s of [0, 0.5] s
    frames = _decode(tmp_path / "squat.mp4", 320, 240)
    assert len(frames) == log.counters["video_frames"]
    assert frames.std() > 10.0, "frames are blank"
    plain = tmp_path / "plain.mp4"
    simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, video=plain,
             video_config=VideoConfig(width=320, height=240, fps=20, markers=False))
    marked = frames[0].astype(int)
    unmarked = _decode(plain, 320, 240)[0].astype(int)
    # same state, same camera: only the markers (CoM, ZMPs, force arrows) differ
    changed = (np.abs(marked - unmarked).max(axis=2) > 40).sum()
    assert changed > 30, changed  # 84 px at 320 x 240 when written


def test_video_config_errors():
    with pytest.raises(VideoError, match="even"):
        VideoConfig(width=321, height=240)
    with pytest.raises(VideoError, match="positive integer"):
        VideoConfig(fps=0)


@pytest.mark.parametrize(("name", "value"), [
    ("camera_distance_m", -3.0), ("camera_distance_m", float("nan")), ("camera_distance_m", "3"),
    ("camera_azimuth_deg", float("inf")), ("camera_elevation_deg", None), ("markers", "no"),
    ("force_scale_m_per_N", -0.002)])
def test_a_video_configs_camera_and_markers_are_checked(name, value):
    """A camera behind the CoM, a NaN angle, markers="no" (read as on) or a negative force
    scale (arrows turned round) are refused naming the setting; they were taken."""
    from qpforce import ConfigError

    with pytest.raises(ConfigError, match=f"VideoConfig.{name} must be"):
        VideoConfig(**{name: value})
    assert VideoConfig(camera_distance_m=3, markers=np.bool_(False)).camera_distance_m == 3


def test_cli_video(tmp_path):
    from qpforce.cli import main

    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "0.2", "--quiet", "--out", str(out),
                 "--video", str(out / "v.mp4"), "--video-size", "160x120"]) == 0
    assert 6 <= len(_decode(out / "v.mp4", 160, 120)) <= 7  # 30 fps over 0.2 s
    assert main(["run", "squat", "--duration", "0.2", "--quiet", "--out", str(out),
                 "--video", str(out / "v.mp4"), "--video-size", "big"]) == 2


def test_viewer_without_display_is_a_clear_error(monkeypatch, model1):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(VideoError, match="display"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.01, viewer=True)


@pytest.mark.parametrize("flag, value", [("--video-size", "160x120"), ("--video-fps", "10")])
def test_cli_video_settings_without_a_video_are_refused(tmp_path, capsys, flag, value):
    from qpforce.cli import main

    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "0.05", "--quiet", "--out", str(out),
                 flag, value]) == 2
    assert "no --video" in capsys.readouterr().err
    assert not (out / "metrics.json").exists()  # refused before the run


@pytest.mark.parametrize("name, message", [
    ("v2.gif", "one of .mp4, .m4v, .mkv, .mov"),
    ("noext", "one of .mp4, .m4v, .mkv, .mov"),
    ("adir.mp4", "it is a directory"),
])
def test_cli_video_path_ffmpeg_cannot_write_is_refused_before_the_run(tmp_path, capsys, name,
                                                                      message):
    from qpforce.cli import main

    (tmp_path / "adir.mp4").mkdir()
    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "1", "--quiet", "--out", str(out),
                 "--video", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert "--video: " in err and message in err, err
    assert not (out / "metrics.json").exists()  # refused before the run
    assert not (tmp_path / "v2.gif").exists() and not (tmp_path / "noext").exists()


def test_an_ffmpeg_failure_quotes_ffmpegs_message(tmp_path, model1, monkeypatch):
    """ffmpeg cannot put H.264 in a GIF: the error says what ffmpeg said, not nothing, and the
    empty file it left is removed."""
    import qpforce.sim.video as video

    monkeypatch.setattr(video, "VIDEO_SUFFIXES", (*video.VIDEO_SUFFIXES, ".gif"))
    path = tmp_path / "v.gif"
    with pytest.raises(VideoError, match=r"ffmpeg .*/v\.gif \(exit status [1-9]\d*\): \S") \
            as caught:
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, video=path,
                 video_config=VideoConfig(width=160, height=120))
    assert "gif" in str(caught.value).split("): ", 1)[1]  # ffmpeg's own words
    assert not path.exists()


def test_a_video_fps_above_the_control_rate_is_refused(tmp_path, capsys):
    """One frame at most per 1 ms control tick: a higher fps would label the frames shorter
    than they are and the video play too fast."""
    from qpforce.cli import main

    assert VideoConfig(fps=1000).fps == 1000
    with pytest.raises(VideoError, match="at most 1000 .*1 ms control tick.*got 5000"):
        VideoConfig(fps=5000)
    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "0.2", "--quiet", "--out", str(out),
                 "--video", str(tmp_path / "v.mp4"), "--video-fps", "5000"]) == 2
    assert "fps must be at most 1000" in capsys.readouterr().err
    assert not (out / "metrics.json").exists() and not (tmp_path / "v.mp4").exists()


def test_a_frame_larger_than_an_offscreen_framebuffer_is_refused_before_the_run(tmp_path,
                                                                                capsys):
    """``--video-size 100000x100000`` ran, then said offscreen rendering failed and to
    install libegl1, which was there: the frame was too large. Beyond 8192 px a side it is
    refused when the video is set, before the run; a framebuffer the driver refuses is said
    to be one."""
    from qpforce.cli import main
    from qpforce.sim.video import MAX_SIDE_PX, make_renderer

    assert VideoConfig(width=MAX_SIDE_PX, height=2).width == MAX_SIDE_PX
    for size in ({"width": 100_000}, {"height": MAX_SIDE_PX + 2}):
        with pytest.raises(VideoError, match=f"must be at most {MAX_SIDE_PX} px .*offscreen "
                                             f"framebuffer"):
            VideoConfig(**size)
    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "0.2", "--quiet", "--out", str(out),
                 "--video", str(tmp_path / "v.mp4"), "--video-size", "100000x100000"]) == 2
    err = capsys.readouterr().err
    assert "VideoConfig.width must be at most 8192 px" in err and "libegl1" not in err
    assert not (out / "metrics.json").exists() and not (tmp_path / "v.mp4").exists()

    class Incomplete:
        def __init__(self, *args):
            raise RuntimeError("Offscreen framebuffer is not complete, error 0x8cd6")

    import mujoco

    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(mujoco, "Renderer", Incomplete)
        with pytest.raises(VideoError, match="cannot make a framebuffer of 640 x 480 px") \
                as caught:
            make_renderer(model, 640, 480)
    assert "libegl1" not in str(caught.value)
