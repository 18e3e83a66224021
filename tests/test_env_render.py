"""Rendering: RGB frames, the headless "human" mode, ``tethernet animate``; the env docstrings."""

import doctest
import importlib

import gymnasium as gym
import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym import render
from tethernet_gym.cli import main

COARSE = "chen2019-coarse"


@pytest.fixture(scope="module")
def run():
    # bands that end at half a mesh length are sure to tear once the net opens, whatever the
    # calibrated preset's band geometry is
    return tg.simulate(
        [0.5, 0.5, 0.5], COARSE, snapshot_interval=0.1, band_start_ratio=0.1, band_end_ratio=0.5
    )


def red_pixels(img):
    return int(((img[..., 0] > 200) & (img[..., 1] < 60) & (img[..., 2] < 60)).sum())


def test_rgb_array_frame_after_reset_and_after_step():
    env = gym.make("TetherNet-v0", preset=COARSE, render_mode="rgb_array")
    env.reset(seed=0)
    launch = env.render()
    env.step([2.0, 5.0, 8.0])
    flown = env.render()
    for f in (launch, flown):
        assert f.dtype == np.uint8 and f.shape == (*render.FRAME_SIZE[::-1], 3)
    assert not np.array_equal(launch, flown)
    # the same deployment draws the same picture
    env.reset(seed=0)
    env.step([2.0, 5.0, 8.0])
    np.testing.assert_array_equal(env.render(), flown)


def test_frame_marks_broken_bands_in_red(run):
    k = render.snapshot_index(run, "end")
    assert run.snapshots.broken_stitches[k].sum() > 0
    assert run.snapshots.broken_stitches[0].sum() == 0
    # red crosses where bands tore; at launch only the legend's (the colour map has no red)
    assert red_pixels(render.frame(run, k)) > red_pixels(render.frame(run, 0)) + 15


def test_snapshot_index_choices(run):
    n = len(run.snapshots.t)
    assert render.snapshot_index(run, "end") == n - 1
    assert 0 <= render.snapshot_index(run, "w_max") < n
    assert render.snapshot_index(run, 0.0) == 0
    with pytest.raises(ValueError, match="at="):
        render.snapshot_index(run, "middle")
    no_snaps = tg.simulate([2.0, 5.0, 8.0], COARSE, snapshot_interval=0)
    with pytest.raises(ValueError, match="snapshot_interval"):
        render.frame(no_snaps)


def test_human_mode_headless_does_not_crash(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make("TetherNet-v0", preset=COARSE, render_mode="human")
    env.reset(seed=0)
    env.step([1.0, 1.0, 1.0])
    assert env.render() is None
    env.close()


def test_render_mode_is_validated():
    from tethernet_gym.envs import TetherNetEnv

    with pytest.raises(ValueError, match="render_mode"):
        TetherNetEnv(COARSE, render_mode="ascii")
    with pytest.raises(ValueError, match="render_at"):
        TetherNetEnv(COARSE, render_at="middle")


def test_animate_writes_a_gif(tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "net.gif"
    code = main(
        [
            "animate",
            "--preset",
            COARSE,
            "--design",
            "2,5,8",
            "--out",
            str(out),
            "--set",
            "snapshot_interval=0.25",
            "--json",
        ]
    )
    assert code == 0
    payload = capsys.readouterr().out
    assert '"frames"' in payload and '"de"' in payload
    with Image.open(out) as im:
        assert im.n_frames >= 3 and im.size == render.FRAME_SIZE


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--design", "1,2"], "design"),
        (["--out", "x.mp4"], "--out"),
        (["--set", "snapshot_interval=0"], "snapshot_interval"),
        (["--every", "0"], "--every"),
    ],
)
def test_animate_bad_input_exits_2_with_one_line(argv, message, tmp_path, capsys):
    args = ["animate", "--preset", COARSE, "--out", str(tmp_path / "a.gif")]
    code = main(args + argv)
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("module", ["tethernet", "randomized", "robust"])
def test_docstring_examples_run(module):
    mod = importlib.import_module(f"tethernet_gym.envs.{module}")
    result = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_rendering_keeps_the_users_pyplot_backend():
    import subprocess
    import sys

    code = (
        "import matplotlib; matplotlib.use('svg'); import matplotlib.pyplot as plt\n"
        "import gymnasium as gym, tethernet_gym\n"
        "env = gym.make('TetherNet-v0', preset='chen2019-coarse', render_mode='rgb_array')\n"
        "env.reset(seed=0); env.render(); print(plt.get_backend())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "svg"


# -- figure fixes of issue 16 -----------------------------------------------------------------
def test_figure_file_names_are_short_and_titles_plain(run, tmp_path):
    """File names were ``fig20_net_shapes_design__0_5___2_29_...png`` and titles numpy
    reprs (``[0.5 , 0.5 , 0.5 ]``) before issue 16."""
    from tethernet_gym import plots
    from tethernet_gym.design import design_label

    label = design_label(run.design)
    assert label == "design [0.5, 0.5, 0.5]"
    files = plots.save_all({"uncontrolled": run, label: run}, tmp_path)
    names = sorted(f.name for f in files)
    assert "fig20_net_shapes_1_uncontrolled.png" in names
    assert "fig20_net_shapes_2_design.png" in names
    assert all("__" not in n and len(n) <= 40 for n in names), names
    title = render.design_title(run)
    assert title.startswith("design [0.5, 0.5, 0.5], de = ") and "array" not in title
    assert title.endswith(" m (one run)"), title  # a single deployment, not an ensemble


def test_pilot_trajectories_have_a_legend(run):
    """Fig. 21 had four unlabelled pilot curves."""
    from tethernet_gym import plots

    fig = plots.pilot_trajectories({"a": run, "b": run})
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        assert [t.get_text() for t in legend.get_texts()] == [
            f"pilot mass {i}" for i in (1, 2, 3, 4)
        ]


def test_tension_colour_scale_follows_the_data(run):
    """The colour bar ran to the flight's peak tension, a spike of a few milliseconds, so
    nearly every thread of nearly every frame was the bottom colour. The scale is now the 99th
    percentile of the positive tensions: at most 1 % of them saturate, and a sizeable share
    of the threads reaches the upper half of the colours."""
    t = run.snapshots.tensions
    positive = t[t > 0]
    scale = render.tension_scale(run)
    assert scale < positive.max()
    assert np.sum(positive > scale) <= np.ceil(0.01 * positive.size)
    assert np.mean(positive > 0.5 * scale) > 0.02
    # the frame's colour bar uses it: compose a frame and read the bar's limits
    fig = render._figure(render.FRAME_SIZE, render.FRAME_DPI)
    render._compose(fig, run, 1, radius=1.0, vmax=scale, title=None)
    bar_axes = fig.axes[-1]
    assert max(bar_axes.get_ylim()) == pytest.approx(scale)


def test_animate_reports_progress(tmp_path, capsys):
    """``tethernet animate`` printed nothing for about a minute while it worked."""
    out = tmp_path / "a.gif"
    code = main(
        ["animate", "--preset", COARSE, "--out", str(out), "--every", "8", "--set", "t_max=1.0"]
    )
    err = capsys.readouterr().err
    assert code == 0, err
    assert "simulating the deployment" in err
    assert "frames" in err and "100%" in err


def test_frame_only_writes_the_frame_and_no_timing(tmp_path):
    """``--frame-only`` renders the committed frame without rewriting the speed files (whose
    numbers need a quiet machine)."""
    pytest.importorskip("PIL")
    from studies import vector_env_speed

    assert vector_env_speed.main(["--frame-only", "--out", str(tmp_path / "env")]) == 0
    assert sorted(p.name for p in (tmp_path / "env").iterdir()) == ["frame_x_star.png"]
