"""The grain picture draws every grain of a dump frame, at its place and size, coloured by vx."""
import numpy as np
import pytest

from analysis.science import grain_pictures as gp

DT = 1e-4  # [s] LAMMPS step of the fake dump


def write_dump(path, frames):
    """A LAMMPS custom dump (id type x y z vx vy vz radius) of ``frames``: list of (step, rows)."""
    with open(path, "w") as fh:
        for step, rows in frames:
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\n")
            fh.write("ITEM: BOX BOUNDS pp ff pp\n0 2.0\n0 1.0\n-0.05 0.05\n")
            fh.write("ITEM: ATOMS id type x y z vx vy vz radius\n")
            for r in rows:
                fh.write(" ".join(f"{v:g}" for v in r) + "\n")


@pytest.fixture
def dump(tmp_path):
    rows0 = [(1, 2, 0.05, 0.05, 0, 0, 0, 0, 0.05), (2, 2, 0.15, 0.05, 0, 0, 0, 0, 0.05),
             (3, 1, 0.5, 0.3, 0, 1.5, 0, 0, 0.06), (4, 1, 1.5, 0.5, 0, 3.0, 0, 0, 0.04)]
    rows1 = [r[:5] + (0.0,) + r[6:] for r in rows0]  # at rest
    path = tmp_path / "dump.lammpstrj"
    write_dump(path, [(0, rows0), (1000, rows1)])
    return path


def test_frame_is_read_with_times_in_seconds(dump):
    u = gp.open_dump(dump, dt=DT)
    assert gp.frame_nearest(u, 0.09) == 1 and gp.frame_nearest(u, 0.02) == 0
    frame = gp.read_frame(u, 0)
    assert frame["time"] == pytest.approx(0.0)
    np.testing.assert_allclose(sorted(frame["radius"]), [0.04, 0.05, 0.05, 0.06])
    np.testing.assert_allclose(sorted(frame["vx"]), [0, 0, 1.5, 3.0])


def test_figure_draws_each_grain_coloured_by_vx(dump):
    import matplotlib

    matplotlib.use("Agg")
    fig = gp.grain_figure(dump, DT, {"moving": 0.0, "at rest": 0.1})
    ax = fig.axes[0]
    flow, base = ax.collections[0], ax.collections[1]
    assert len(flow.get_offsets()) == 2 and len(base.get_offsets()) == 2
    np.testing.assert_allclose(sorted(flow.get_array()), [1.5, 3.0])
    assert flow.get_clim()[1] == pytest.approx(np.percentile([1.5, 3.0], 99.5))
    rest = fig.axes[1].collections[0]
    np.testing.assert_allclose(rest.get_array(), [0.0, 0.0])
    assert "t = 0.1000 s (step 1000)" in fig.axes[1].get_title()  # the frame's own time and step
    assert "nearest" not in fig.axes[1].get_title()
    near = gp.grain_figure(dump, DT, {"asked 0.07 s": 0.07})
    assert "t = 0.1000 s (step 1000): the dump frame nearest 0.0700 s" in near.axes[0].get_title()


def test_title_and_panel_titles_clear_of_the_colour_bar(dump):
    """The colour bar lies below the panels (constrained layout): no title box overlaps it."""
    import matplotlib

    matplotlib.use("Agg")
    fig = gp.grain_figure(dump, DT, {"a long label of the first panel, as long as the real ones": 0.0,
                                     "on the flat plane, at rest (|v_COM| < v_stop at 0.1000 s)": 0.1},
                          title="h = 12 d, θ = 24°, width 16 d, seed 1")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    panels, (bar,) = fig.axes[:2], fig.axes[2:]
    bar_box = bar.get_tightbbox(renderer)
    for box in [ax.title.get_window_extent(renderer) for ax in panels] + [fig._suptitle.get_window_extent(renderer)]:
        assert not box.overlaps(bar_box)
        assert box.y0 > bar_box.y1  # titles above the bar
