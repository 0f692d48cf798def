"""Tests of stretchcap.imaging: sub-pixel width and thickness gauges.

The frames are drawn by the small renderer below, written for these tests and independent of
``stretchcap.virtual_lab``: every boundary is a Gaussian-blurred step, evaluated exactly with erf
at 4 × 4 points per pixel (the pixel's area integral), times an uneven illumination, plus
Gaussian noise, quantised to 8 or 16 bit.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from scipy.ndimage import gaussian_filter1d, median_filter
from scipy.special import erf

from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.imaging import (
    ThicknessTracker,
    measure_frames,
    measure_thickness,
    measure_width,
)
from stretchcap.io.frames import frame_paths, read_gray

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SS = (np.arange(4) + 0.5) / 4 - 0.5  # supersampling offsets inside a pixel [px]


def render(
    bounds,
    levels,
    shape=(500, 240),
    sigma=1.5,
    tilt_deg=0.0,
    noise=2.0,
    light=0.2,
    bits=8,
    seed=0,
    texture=None,
):
    """A frame whose intensity steps from levels[k] to levels[k+1] at bounds[k](v) [px].

    u is the coordinate across the strip (columns, tilted by ``tilt_deg``), v along it (rows,
    from the frame's centre). ``texture(v)`` multiplies the level between bounds[1] and
    bounds[2] (the dielectric) when given. Light: 1 + light·(x/m − ½) + ½·light·(y/n − ½).
    """
    n, m = shape
    y, x = np.mgrid[0:n, 0:m].astype(float)
    t = np.radians(tilt_deg)
    acc = np.zeros(shape)
    for dy in SS:
        for dx in SS:
            u = (x + dx) * np.cos(t) - (y + dy - 0.5 * (n - 1)) * np.sin(t)
            v = (y + dy - 0.5 * (n - 1)) * np.cos(t) + (x + dx) * np.sin(t)
            steps = [0.5 * (1 + erf((u - b(v)) / (np.sqrt(2) * sigma))) for b in bounds]
            value = np.full(shape, float(levels[0]))
            for k, step in enumerate(steps):
                value += (levels[k + 1] - levels[k]) * step
            if texture is not None:
                value += (texture(v) - 1.0) * levels[2] * steps[1] * (1 - steps[2])
            acc += value
    acc /= SS.size**2
    illum = 1 + light * (x / m - 0.5) + 0.5 * light * (y / n - 0.5)
    rng = np.random.default_rng(seed)
    full = 2**bits - 1
    img = (acc * illum + rng.normal(0.0, noise, shape)) * full / 255.0
    return np.clip(np.rint(img), 0, full).astype(np.uint8 if bits == 8 else np.uint16)


def strip(width, centre=120.0, dark=True, **kw):
    """A strip ``width`` px wide centred at ``centre`` px (at the frame's middle row)."""
    levels = (200, 50, 200) if dark else (40, 210, 40)
    half = 0.5 * width
    return render([lambda v: centre - half, lambda v: centre + half], levels, **kw)


def cases(n, seed):
    rng = np.random.default_rng(seed)
    for i in range(n):
        yield dict(
            width=rng.uniform(40, 160),
            centre=120 + rng.uniform(-8, 8),
            dark=bool(i % 2),
            sigma=rng.uniform(1.0, 2.0),
            tilt_deg=rng.uniform(-2.0, 2.0),
            noise=rng.uniform(1.0, 4.0),
            light=rng.uniform(0.0, 0.3),
            seed=i,
        )


# ---------------------------------------------------------------------------------------------
# accuracy on rendered frames


@pytest.mark.parametrize("method", ["centroid", "erf"])
def test_width_accuracy(method):
    errors, tilts = [], []
    for case in cases(16, seed=4):
        image = strip(**case)
        r = measure_width(image, px_per_mm=10.0, roi_mm=40.0, method=method)
        assert r.flags == () and r.rows_used == 400
        assert r.polarity == ("dark" if case["dark"] else "light")
        errors.append(r.value_mm * 10.0 - case["width"])
        tilts.append(r.tilt_deg - case["tilt_deg"])
    errors = np.array(errors)
    # targets of issue 4: RMS <= 0.05 px, max <= 0.15 px
    assert np.sqrt(np.mean(errors**2)) <= 0.05
    assert np.abs(errors).max() <= 0.15
    # tilt from the centre-line fit over 400 rows: 0.05° is 0.35 px of drift end to end
    assert np.abs(tilts).max() < 0.05


def test_width_horizontal_16bit_and_colour():
    case = dict(width=83.27, tilt_deg=-1.3, sigma=1.7, noise=3.0, seed=9)
    image = strip(**case, bits=16)
    r = measure_width(image.T.copy(), px_per_mm=10.0, axis="horizontal")
    assert r.value_mm * 10 == pytest.approx(83.27, abs=0.15)  # max error target of issue 4
    bgr = cv2.cvtColor(strip(**case), cv2.COLOR_GRAY2BGR)
    assert measure_width(bgr, 10.0).value_mm * 10 == pytest.approx(83.27, abs=0.15)


def side_view(thickness, electrode=18.0, centre=120.0, **kw):
    """Light dielectric between dark electrodes, on a light background (side view)."""
    half = 0.5 * thickness
    bounds = [
        lambda v: centre - half - electrode,
        lambda v: centre - half,
        lambda v: centre + half,
        lambda v: centre + half + electrode,
    ]
    return render(bounds, (190, 30, 220, 30, 190), **kw)


def test_thickness_accuracy():
    errors = []
    for case in cases(12, seed=7):
        case.pop("dark")
        t = case.pop("width") * 0.5
        r = measure_thickness(side_view(t, **case), px_per_mm=10.0, roi_mm=40.0)
        assert r.flags == ()
        errors.append(r.value_mm * 10.0 - t)
    errors = np.array(errors)
    assert np.sqrt(np.mean(errors**2)) <= 0.05  # issue 4 target
    assert np.abs(errors).max() <= 0.15


# ---------------------------------------------------------------------------------------------
# tracking the same material


def _series(grip_moves: bool):
    """Side views of a sample stretched by λ: material point X sits at v = v_fix + λ (X − X_fix).

    The dielectric's thickness varies along the material, t(X) = 40 + 6 sin(2π X / 300) px,
    and thins as t/√λ; a smooth random texture rides on it. Returns frames, λs, and the true
    mean thickness of the material first centred in the frame over 200 px.
    """
    rng = np.random.default_rng(3)
    grid = np.arange(-2000, 2000)
    smooth = gaussian_filter1d(rng.normal(size=grid.size), 3.0)
    tex = 1 + 0.1 * smooth / smooth.std()  # ±10 % brightness texture along the material

    def thick(X):
        return 40.0 + 6.0 * np.sin(2 * np.pi * X / 300.0)

    frames, truth = [], []
    stretches = [1.0, 1.03, 1.07, 1.12, 1.18, 1.25]
    for i, lam in enumerate(stretches):
        fix = -250.0 if not grip_moves else -250.0 + 15.0 * i  # the lower grip, px from centre

        def material(v, lam=lam, fix=fix):
            return fix + (v - fix) / lam

        def lo(v, lam=lam, material=material):
            return 120.0 - 0.5 * thick(material(v)) / np.sqrt(lam)

        def hi(v, lam=lam, material=material):
            return 120.0 + 0.5 * thick(material(v)) / np.sqrt(lam)

        bounds = [lambda v, lo=lo: lo(v) - 18.0, lo, hi, lambda v, hi=hi: hi(v) + 18.0]

        def texture(v, material=material):
            return np.interp(material(v), grid, tex)

        image = render(bounds, (190, 30, 220, 30, 190), shape=(600, 240), sigma=1.4, seed=i,
                       texture=texture, light=0.1)  # fmt: skip
        frames.append(image)
        X = np.linspace(-100, 100, 801)  # the tracked material, frame-0 coordinates
        truth.append(np.mean(thick(X) / np.sqrt(lam)))
    return frames, stretches, truth


@pytest.mark.parametrize("grip_moves", [False, True])
@pytest.mark.parametrize("given_stretch", [True, False])
def test_tracker_follows_material(grip_moves, given_stretch):
    frames, stretches, truth = _series(grip_moves)
    tracker = ThicknessTracker(px_per_mm=10.0, roi_mm=20.0)
    for image, lam, t in zip(frames, stretches, truth, strict=True):
        r = tracker.update(image, lam if given_stretch else None)
        # the same material: 0.15 px (issue 4's max error) plus 0.1 px for tracking error of
        # ~1 px on a thickness slope of ≤ 0.13 px/px
        assert r.value_mm * 10 == pytest.approx(t, abs=0.25)
    # a fixed region instead would read the wrong material by the last frame
    fixed = measure_thickness(frames[-1], 10.0, roi_mm=20.0)
    assert abs(fixed.value_mm * 10 - truth[-1]) > 0.5


# ---------------------------------------------------------------------------------------------
# flags instead of exceptions


def test_width_bevel_with_groove():
    """The silhouette's edge, not the strongest gradient: each edge a ramp of two half steps
    4 px apart (a bevel, 50 % point at its centre by symmetry) with a dark groove 11–15 px
    inside whose gradient is steeper than the ramp's (as on the imada frames' ridges)."""
    errors = []
    for case in cases(8, seed=5):
        w, c = case.pop("width"), case.pop("centre")
        e0, e1 = c - 0.5 * w, c + 0.5 * w
        bounds = [e0 - 2, e0 + 2, e0 + 11, e0 + 15, e1 - 15, e1 - 11, e1 - 2, e1 + 2]
        levels = (10, 95, 180, 30, 180, 30, 180, 95, 10)
        case.pop("dark")
        image = render([lambda v, b=b: b for b in bounds], levels, **case)
        r = measure_width(image, 10.0, 40.0)
        assert r.polarity == "light" and r.rows_used == 400
        errors.append(r.value_mm * 10 - w)
    errors = np.array(errors)
    # targets of issue 4: RMS <= 0.05 px, max <= 0.15 px (locking on the grooves: -30 px)
    assert np.sqrt(np.mean(errors**2)) <= 0.05
    assert np.abs(errors).max() <= 0.15


def test_flags():
    base = dict(width=80.0, sigma=1.5, noise=2.0, seed=1)
    assert measure_width(None, 10.0).flags == ("unreadable",)
    assert measure_width(np.full((500, 240), 128, np.uint8), 10.0).flags == ("blank",)
    assert "saturated" in measure_width(np.full((500, 240), 255, np.uint8), 10.0).flags
    half = np.full((500, 240), 65535, np.uint16)
    half[:, :110] = 1000  # 54 % of the region at the top of the scale, a dark strip beside
    assert "saturated" in measure_width(half, 10.0).flags
    half[:, :130] = 1000  # 46 %: not saturated
    assert "saturated" not in measure_width(half, 10.0).flags
    bright = np.full((500, 240), 0.5, np.float32)
    bright[:, 100:] = 2.0  # a float frame: its top of the scale is its maximum
    assert "saturated" in measure_width(bright, 10.0).flags
    noise = np.random.default_rng(0).normal(128, 3, (500, 240)).clip(0, 255).astype(np.uint8)
    assert measure_width(noise, 10.0).flags == ("no-strip",)
    leaving = strip(width=200, centre=200, **{k: v for k, v in base.items() if k != "width"})
    assert "touches-border" in measure_width(leaving, 10.0).flags
    tilted = measure_width(strip(tilt_deg=4.0, **base), 10.0, max_tilt_deg=3.0)
    assert "tilt-above-limit" in tilted.flags and tilted.tilt_deg == pytest.approx(4, abs=0.05)
    long = measure_width(strip(**base), 10.0, roi_mm=80.0)
    assert "roi-longer-than-strip" in long.flags and long.rows_used == 500
    faint = strip(**base) // 16 + 100  # a step of 9 levels: below 5 % of 255
    assert "low-contrast" in measure_width(faint, 10.0).flags
    blot = strip(**base)
    blot[200:230, 70:90] = 50  # a dark blot on the left edge over 30 rows
    r = measure_width(blot, 10.0)
    assert "outliers-rejected" in r.flags and r.rows_used <= 380
    assert r.value_mm * 10 == pytest.approx(80.0, abs=0.15)


def test_bad_options():
    with pytest.raises(StretchcapError, match="px_per_mm"):
        measure_width(strip(80.0), -1.0)
    with pytest.raises(StretchcapError, match="axis"):
        measure_width(strip(80.0), 10.0, axis="diagonal")
    with pytest.raises(StretchcapError, match="no such file"):
        frame_paths(["/nonexistent/frame.png"])


# ---------------------------------------------------------------------------------------------
# many frames and the CLI


@pytest.fixture()
def frame_dir(tmp_path):
    widths = [90.0, 88.5, 87.2]
    for i, w in enumerate(widths):
        cv2.imwrite(str(tmp_path / f"f_{i * 5}.png"), strip(w, tilt_deg=0.5, seed=i))
    data = (tmp_path / "f_5.png").read_bytes()
    (tmp_path / "f_20.png").write_bytes(data[: len(data) // 2])  # truncated
    (tmp_path / "f_30.tif").write_text("not an image")
    return tmp_path, widths


def test_measure_frames(frame_dir):
    folder, widths = frame_dir
    one = measure_frames([folder], "width", px_per_mm=10.0, workers=1)
    two = measure_frames([folder], "width", px_per_mm=10.0, workers=2)
    assert list(one.columns) == ["frame", "width_mm", "width_std_mm", "rows_used", "flags",
                                 "width_u_mm", "width_u_sys_mm"]  # fmt: skip
    assert list(one.frame) == ["f_0.png", "f_5.png", "f_10.png", "f_20.png", "f_30.tif"]
    np.testing.assert_allclose(one.width_mm[:3] * 10, widths, atol=0.15)  # issue 4 max error
    assert list(one["flags"]) == ["", "", "", "unreadable", "unreadable"]
    assert one.equals(two)
    thick = measure_frames([folder], "thickness", px_per_mm=10.0, roi_mm=30.0, workers=2)
    assert list(thick.columns)[1:3] == ["thickness_mm", "thickness_std_mm"]
    # the centre checked as the manifest's width_roi_centre_mm (io.analysis_table.roi_centre)
    for kind, centre in (("width", float("inf")), ("thickness", 2.0)):
        with pytest.raises(StretchcapError, match=f"width_roi_centre_mm = {centre}: "):
            measure_frames([folder], kind, px_per_mm=10.0, workers=1, roi_centre_mm=centre)


def test_measure_frames_reports_progress(frame_dir):
    folder, _ = frame_dir
    calls = []

    def progress(done, total):
        calls.append((done, total))

    table = measure_frames([folder], "width", px_per_mm=10.0, workers=1, progress=progress)
    assert calls == [(i, 5) for i in range(6)] and len(table) == 5
    with pytest.raises(StretchcapError, match="progress = True"):  # the old bool flag is gone
        measure_frames([folder / "f_0.png"], "width", px_per_mm=10.0, workers=1, progress=True)


def test_cli_measure(frame_dir, tmp_path, capsys):
    folder, widths = frame_dir
    out = tmp_path / "w.csv"
    assert main(["measure", "width", str(folder / "f_0.png"), "--px-per-mm", "10",
                 "--out", str(out), "--workers", "1"]) == 0  # fmt: skip
    lines = out.read_text().splitlines()
    assert lines[0] == "frame,width_mm,width_std_mm,rows_used,flags,width_u_mm,width_u_sys_mm"
    assert float(lines[1].split(",")[1]) == pytest.approx(widths[0] / 10, abs=0.015)
    assert main(["measure", "width", str(folder), "--px-per-mm", "10", "--workers", "1"]) == 0
    assert capsys.readouterr().out.count("\n") == 6
    assert main(["measure", "width", str(tmp_path / "missing.png"), "--px-per-mm", "10"]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["measure", "width", str(folder), "--px-per-mm", "0"]) == 2
    assert main(["measure", "thickness", str(folder), "--px-per-mm", "10", "--workers", "0"]) == 2


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    from stretchcap.virtual_lab import simulate_campaign

    # the virtual lab: standard-1 is a width view (10 px/mm), standard-2 a thickness view
    return simulate_campaign(tmp_path_factory.mktemp("lab") / "c", ["standard"], 2, seed=1)


def test_cli_measure_scale_from_manifest(campaign, tmp_path, capsys):
    out, ref = tmp_path / "m.csv", tmp_path / "r.csv"
    args = ["measure", "width", "--workers", "1", "--out"]
    assert main([*args, str(out), "--experiment", str(campaign), "--sample", "standard-1"]) == 0
    frames = str(campaign / "standard-1" / "frames")
    assert main([*args, str(ref), frames, "--px-per-mm", "10"]) == 0  # the manifest's scale
    assert out.read_text() == ref.read_text()
    got = pd.read_csv(out, keep_default_na=False)
    truth = pd.read_csv(campaign / "truth" / "standard-1.csv").query("kind == 'frame'")
    assert list(got.frame) == list(truth.frame) and set(got["flags"]) == {""}
    # 0.15 px at 10 px/mm: issue 4's max error (the other view's 60 px/mm would be 6 × off)
    np.testing.assert_allclose(got.width_mm, truth.width_mm, atol=0.015)
    one = str(campaign / "standard-1" / "frames" / "frame_0003.png")
    assert main(["measure", "width", one, "--experiment", str(campaign / "experiment.toml"),
                 "--sample", "standard-1", "--workers", "1"]) == 0  # fmt: skip
    assert capsys.readouterr().out.count("\n") == 2


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["F.png", "--px-per-mm", "10", "--experiment", "C", "--sample", "standard-1"], "not both"),
        (["F.png"], "--px-per-mm F or --experiment"),
        (["--px-per-mm", "10"], "no FRAME"),
        (["--experiment", "C"], "go together"),
        (["--experiment", "C", "--sample", "standard-9"], "samples: standard-1, standard-2"),
        (["--experiment", "C", "--sample", "standard-2"], "thickness view"),
        (["--experiment", "C/missing.toml", "--sample", "standard-1"], "missing.toml"),
    ],
)
def test_cli_measure_scale_errors(campaign, capsys, args, message):
    argv = ["measure", "width", *(a.replace("C", str(campaign)) if a.startswith("C") else a
                                  for a in args)]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("stretchcap: error:") and message in err


# ---------------------------------------------------------------------------------------------
# real frames


def _real(folder: str, pattern: str) -> list[Path]:
    path = DATA / folder
    files = sorted(path.glob(pattern))
    if not files:
        pytest.skip(f"reference data ../shared/data/{folder}/{pattern} not present "
                    "(see shared/data/README.md)")  # fmt: skip
    return files


def test_mudic_frames():
    """The speckled dog-bone (SOURCE.md: gauge ≈ 230–236 px wide in ut_151, neck in ut_236)."""
    files = _real("mudic_frames", "ut_*.tif")
    # scale: 1 px/mm, i.e. results in px; the region is rows 300–1700 of the gauge section
    widths = [measure_width(read_gray(p), 1.0, roi_mm=1400.0).value_mm for p in files]
    assert all(np.isfinite(widths))
    assert 228 <= widths[0] <= 240  # SOURCE.md's estimate, ±4 px for its threshold choice
    assert np.all(np.diff(widths) < 0)  # shrinks as the specimen is stretched


def test_imada_frames():
    """A bright printed-polymer specimen on black, length horizontal (SOURCE.md)."""
    files = _real("imada_ut/img_png", "Cam_*.png")
    # the gauge section: columns 380–580 (the taper ends near x ≈ 300); 1 px/mm → px
    results = [measure_width(read_gray(p), 1.0, 200.0, axis="horizontal", roi_centre_px=480.0)
               for p in files]  # fmt: skip
    widths = np.array([r.value_mm for r in results[:143]])
    assert np.all(np.isfinite(widths)) and all(r.polarity == "light" for r in results[:143])
    assert 75 <= np.median(widths[:20]) <= 83  # SOURCE.md: "about 75–83 px tall"
    assert min(r.rows_used for r in results[:143]) >= 100  # half the region's 200 rows
    # smooth in time: a one-level change (17 of ≈ 180 levels) along the ≈ 12 px bevel of the
    # upper edge moves that edge by ≈ 12 × 17 / 180 ≈ 1.1 px, 1.4 % of the width; no frame may
    # be off its 5-frame running median by more than that (measured: 0.29 %, frame 117)
    assert np.abs(widths / median_filter(widths, 5, mode="nearest") - 1).max() < 0.015
    assert np.median(np.abs(np.diff(widths))) / widths[0] < 0.01  # measured 0.09 %
    # shrinks as it is stretched: frames 124–143 (necking before the break) more than 5 %
    # below frames 1–20 (measured 73.8 vs 79.4 px, 7.0 %)
    assert np.median(widths[-20:]) < 0.95 * np.median(widths[:20])
    assert results[143].flags != ()  # frame 144: the fracture


@pytest.mark.slow
def test_imada_frames_shared_between_processes_read_as_in_one():
    """The real Imada series (144 camera frames) gauged by this process and two spawned
    workers sharing the frames (issue 13 item 5) gives, row for row, the one-process table."""
    files = _real("imada_ut/img_png", "Cam_*.png")
    args = dict(kind="width", px_per_mm=1.0, roi_mm=200.0, axis="horizontal")
    one = measure_frames(files, workers=1, **args)
    three = measure_frames(files, workers=3, **args)
    pd.testing.assert_frame_equal(three, one)
    assert len(one) == len(files)


def test_cli_measure_roi_centre_moves_the_window(tmp_path, capsys):
    """``measure --roi-centre-mm``: the window's centre along the sample, from the frame's
    centre (+ towards the bottom). A strip 8 mm wide in the frame's upper half and 10 mm in
    its lower half, at 10 px/mm: a 10 mm window centred 10 mm below (above) the centre
    gauges 10 (8) mm; the default straddles both."""
    image = np.full((400, 200), 220.0)
    image[:200, 60:140] = 30.0  # 80 px
    image[200:, 50:150] = 30.0  # 100 px
    path = tmp_path / "steps.png"
    cv2.imwrite(str(path), gaussian_filter1d(image, 1.5, axis=1).astype(np.uint8))
    widths = {}
    for centre in ("10", "-10", "0"):
        argv = ["measure", "width", str(path), "--px-per-mm", "10", "--roi-mm", "10",
                "--roi-centre-mm", centre, "--workers", "1"]  # fmt: skip
        assert main(argv) == 0
        widths[centre] = float(capsys.readouterr().out.splitlines()[1].split(",")[1])
    assert widths["10"] == pytest.approx(10.0, abs=0.02)
    assert widths["-10"] == pytest.approx(8.0, abs=0.02)
    assert 8.5 < widths["0"] < 9.5
    argv = ["measure", "thickness", str(path), "--px-per-mm", "10", "--roi-centre-mm", "1"]
    assert main(argv) == 2
    assert "--roi-centre-mm 1.0: width only (the thickness tracker" in capsys.readouterr().err


def test_the_running_median_agrees_with_numpy_on_every_length():
    """The gauge's running median (outlier rows, the silhouette's bands) against the median
    of NumPy's sliding windows over the series padded with its end values, for every length
    from 1 to 150 and the sizes the gauge asks for (a series shorter than the window gets a
    window of its own length, even or odd: an even window of k values spans k/2 before and
    k/2 - 1 after, and takes the upper of its two middle values, SciPy's convention). SciPy
    1.15.0 and 1.15.1 gave wrong values on many such series (scipy/scipy#22333, fixed by
    #22402 in 1.15.2): on them this fails, and a frame's width uncertainty changed from run
    to run."""
    from stretchcap.imaging.gauge import _running_median

    rng = np.random.default_rng(7)
    for n in range(1, 151):
        values = rng.normal(size=n)
        for size in (5, 61):
            k = min(size, n)
            padded = np.pad(values, (k // 2, (k - 1) // 2), mode="edge")
            windows = np.lib.stride_tricks.sliding_window_view(padded, k)
            expected = np.sort(windows, axis=1)[:, k // 2]
            np.testing.assert_array_equal(
                _running_median(values, size), expected, f"n={n}, size={size}"
            )


def _damaged_frames(folder: Path) -> Path:
    """A JPEG cut before its image data, a TIFF and a BMP each cut in half (what libjpeg,
    libtiff and OpenCV print their own lines for), and a file of text named .png. A JPEG cut
    in half is no test: OpenCV 4.10's libjpeg decodes it whole (grey below the cut)."""
    image = (np.random.default_rng(0).random((200, 300)) * 255).astype(np.uint8)
    folder.mkdir()
    for i, suffix in enumerate((".jpg", ".tif", ".bmp")):
        data = cv2.imencode(suffix, image)[1].tobytes()
        end = data.index(b"\xff\xda") if suffix == ".jpg" else len(data) // 2  # SOS marker
        (folder / f"f_{i}{suffix}").write_bytes(data[:end])
    (folder / "f_3.png").write_text("not an image")
    return folder


@pytest.mark.parametrize("kind", ["width", "thickness"])
def test_measure_of_only_unreadable_frames_is_exit_2_naming_the_folder_and_the_cause(
    kind, tmp_path, capfd
):
    """Issue 24: it exited 0 with a table of unreadable rows and no word, and OpenCV's
    libtiff lines reached stderr; now one line of ours: the folder, the first frame's cause."""
    folder = _damaged_frames(tmp_path / "frames")
    out = tmp_path / "w.csv"
    args = ["measure", kind, str(folder), "--px-per-mm", "10", "--roi-mm", "4", "--workers", "1"]
    assert main([*args, "--out", str(out)]) == 2
    err = _ours(capfd.readouterr().err)
    assert err.count("\n") == 1, err  # ours only: no [ERROR] of OpenCV's, no TIFF_Error
    assert err.startswith(f"stretchcap: error: {folder}: none of its 4 frame(s) could be read")
    assert "(the first, f_0.jpg: not a readable image" in err and not out.exists()


def test_measure_with_one_readable_frame_flags_the_others_in_silence(tmp_path, capfd):
    folder = _damaged_frames(tmp_path / "frames")
    image = np.full((80, 120), 200, np.uint8)
    image[:, 40:80] = 40
    cv2.imwrite(str(folder / "f_4.png"), image)
    out = tmp_path / "w.csv"
    args = ["measure", "width", str(folder), "--px-per-mm", "10", "--roi-mm", "4"]
    assert main([*args, "--workers", "1", "--out", str(out)]) == 0
    rows = out.read_text().splitlines()[1:]
    flagged = [r.split(",")[0] for r in rows if "unreadable" in r]
    assert flagged == ["f_0.jpg", "f_1.tif", "f_2.bmp", "f_3.png"]
    assert _ours(capfd.readouterr().err) == ""


def _ours(err: str) -> str:
    """stderr as the test judges it: all of it where OpenCV's log can be silenced; without
    ``cv2.utils.logging`` (OpenCV 4.10's wheel, the declared floor) OpenCV's own
    ``[ERROR]``/``[ WARN]`` lines cannot be, and are left out here."""
    if hasattr(cv2.utils, "logging"):
        return err
    kept = [line for line in err.splitlines(keepends=True) if line.strip()
            and not line.lstrip().startswith(("[ERROR", "[ WARN", "[WARN"))]  # fmt: skip
    return "".join(kept)


@pytest.mark.parametrize(("light", "seed"), [(0.1, 0), (0.15, 2), (0.2, 2)])
def test_thickness_reads_the_same_where_the_light_beyond_the_electrode_passes_half(light, seed):
    """A side view of uniform thickness (the second renderer, tests/_polygon_frames.py: a
    dielectric 30 px thick between electrodes 12 px thick, on grey 120), lit 1 ± ``light``
    so that the grey beyond an electrode passes the step's half level (125) in part of the
    frame, as on the FE lab's frames: every region along the length reads the thickness
    within 0.1 px, unflagged (measured: within 0.024 px; the coarse search that started
    from the region's side of the electrode took its outer edge for the dielectric's on some
    rows of these frames: 0.64, 1.16, 1.51 px off)."""
    import _polygon_frames

    rng = np.random.default_rng(seed)
    image = _polygon_frames.frame(rng, [(27.0, 40.0), (15.0, 210.0)], 120.0, (480, 200),
                                  100.0, 0.01, 1.0, 2.5, light=light, vignette=0.3)  # fmt: skip
    for r0 in range(0, 361, 20):
        m = measure_thickness(image, 10.0, region=(r0, r0 + 120))
        assert m.flags == () and abs(m.value_mm * 10.0 - 30.0) < 0.1, (r0, m.value_mm, m.flags)
