"""The Python client against a real granserve (conftest.py starts it)."""

import math

import pytest

from granserve import ApiError
from granserve.client import _nested

pandas = pytest.importorskip("pandas")


def test_a_session_runs_and_its_whole_series_comes_as_a_frame(server):
    s = server.session(preset="panels4-C", seed=3, set={"drive.frequency": 50})
    assert s.config()["drive"]["frequency"] == 50
    status = s.run(400)  # waits: no polling loop
    assert status["state"] == "finished"
    df = s.occupation()
    assert len(df) == status["samples"] == 400
    # The one column schema, integers where they are counts and cycles.
    for col in ("t", "cycle", "left_light", "left_heavy", "right_light", "right_heavy"):
        assert col in df.columns
    assert df["cycle"].dtype.kind == "i" and df["left_heavy"].dtype.kind == "i"
    assert list(df["cycle"][:3]) == [1, 2, 3]
    # Every disk is in one of the two compartments at every sample.
    config = s.config()
    disks = sum(sp["count"] for sp in config["species"])
    total = df["left_light"] + df["left_heavy"] + df["right_light"] + df["right_heavy"]
    assert (total == disks).all()
    s.delete()


def test_without_pandas_the_series_is_a_list_of_dicts_of_numbers(server):
    s = server.session(preset="snapshot", seed=1)
    s.run(5)
    rows = s.occupation(as_frame=False)
    assert len(rows) == 5
    assert isinstance(rows[0]["left_light"], int) and isinstance(rows[0]["t"], float)
    assert [r["seq"] for r in rows] == list(range(5))
    assert len(s.occupation(since=3, as_frame=False)) == 2
    s.delete()


def test_errors_carry_the_servers_message_and_field(server):
    with pytest.raises(ApiError) as e:
        server.session(preset="no-such-preset")
    assert e.value.status == 400 and e.value.field == "preset"
    assert "no-such-preset" in e.value.message
    s = server.session(preset="snapshot")
    with pytest.raises(ApiError) as e:
        s.run(-5)
    assert e.value.status == 400 and e.value.field == "cycles"
    with pytest.raises(ApiError) as e:
        server.session("s999999").status()
    assert e.value.status == 404
    with pytest.raises(ValueError):
        _nested({"species.1.mass": 0.1})
    s.delete()


def test_a_run_longer_than_its_timeout_raises_and_keeps_running(server):
    s = server.session(preset="panels4-C")
    with pytest.raises(TimeoutError):
        s.run(None, timeout=0.5)  # until paused: it never ends by itself
    assert s.status()["state"] == "running"
    s.pause()
    assert s.wait(timeout=30)["state"] == "paused"
    s.delete()


def test_analyses_and_pictures(server, tmp_path):
    s = server.session(preset="panels4-C", seed=2)
    s.run(2000)
    regime = s.analysis("regime")
    assert regime["regime"] in ("symmetric", "bistable", "asymmetric", "oscillating")
    residence = s.analysis("residence", threshold=0.8)
    assert residence["analysis"] == "residence"
    png = s.snapshot(tmp_path / "s.png", width=320, height=240, caption=True)
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    # Cropped to the bed with the height left to the server: panels4-C's
    # 40 x 41 cm box holds its grains low, so the picture is wider than high.
    bed = s.snapshot(tmp_path / "bed.png", width=400, height=None, crop=True, cycle=1000)
    with open(bed, "rb") as f:
        head = f.read(24)
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert width == 400 and height < width, (width, height)
    with pytest.raises(ApiError) as e:
        s.snapshot(tmp_path / "no.png", cycle=1e9)
    assert e.value.status == 409 and e.value.field == "cycle"
    try:
        movie = s.movie(tmp_path / "s.mp4", to=10, width=64, height=64, caption=False)
    except ApiError as e:  # a granserve built without libav answers 501
        assert e.status == 501
    else:
        with open(movie, "rb") as f:
            assert b"ftyp" in f.read(16)
    s.delete()


def test_a_mean_field_session_samples_real_numbers(server):
    s = server.session(preset="mft_solut-C", sample_every=0.5)
    s.run(20)
    df = s.occupation()
    assert len(df) == 40
    # The occupation numbers of the mean field conserve each species.
    light = df["left_light"] + df["right_light"]
    assert all(math.isclose(v, light.iloc[0], rel_tol=1e-6) for v in light)
    s.delete()


def test_a_sweep_gives_one_row_per_point_with_its_regime(server):
    sweep = server.sweep(preset="snapshot", axes=["drive.frequency=40,50"], seeds=[1, 2],
                         cycles=20)
    assert sweep.status()["state"] == "done"
    points = sweep.points()
    assert len(points) == 4
    assert "regime" in points.columns
    assert sorted(set(points["seed"])) == [1, 2]
    sweep.delete()


def test_a_phase_diagram_returns_its_result(server):
    job = server.phase_diagram(preset="phase1",
                               config={"sweep": {"nx": 3, "ny": 3, "bisection_steps": 2}})
    result = job.result()
    assert len(result["x"]) == 3 and len(result["R_MF"]) == 3
    assert "transitions" in result
    job.delete()


def test_pandas_reads_a_3e5_sample_series_whole_from_its_url(server):
    # The downloads stopped at 100,000 samples without a word.
    s = server.session(preset="mft_solut-C", sample_every=0.001)
    status = s.run(300)
    assert status["samples"] >= 300_000
    df = pandas.read_csv(f"{server.url}/api/sessions/{s.id}/occupation?format=csv")
    assert len(df) == status["samples"]
    assert list(df["seq"][:3]) == [0, 1, 2] and df["seq"].iloc[-1] == status["samples"] - 1
    s.delete()
