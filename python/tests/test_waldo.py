"""Every function of the `waldo` module against the command line's output on the same
inputs: numbers equal to the last digit, files equal byte for byte, errors carrying the
command's one-line message."""

import json
import shutil

import numpy as np
import pytest

import waldo
from conftest import FIXTURES, csv_rows


# --- hand profiles -------------------------------------------------------------------


def test_the_default_profile_is_the_commands(cli, tmp_path):
    cli.run("hand", "init", "--out", tmp_path / "cli.json")
    waldo.HandProfile().save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert json.loads(waldo.HandProfile().to_json()) == cli.json("hand", "show")


def test_a_profile_loads_saves_and_reads_its_parameters(cli, sim, tmp_path):
    cli.run("calibrate", sim / "set/calibration.csv", "--out", tmp_path / "h.json")
    p = waldo.HandProfile.load(tmp_path / "h.json")
    assert json.loads(p.to_json()) == cli.json("hand", "show", tmp_path / "h.json")
    p.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == (tmp_path / "h.json").read_bytes()
    assert waldo.HandProfile.from_json(p.to_json()) == p
    assert p != waldo.HandProfile()
    shown = cli.run("hand", "show", tmp_path / "h.json").stdout
    row = next(l for l in shown.splitlines() if l.startswith("index.gain.mpj "))
    assert f"{p.param('index.gain.mpj'):.5f}" == row.split()[1]
    with pytest.raises(waldo.WaldoError, match="names no profile parameter"):
        p.param("index.L9")


def test_a_bad_profile_raises_the_commands_message(cli, tmp_path):
    missing = tmp_path / "missing.json"
    with pytest.raises(waldo.WaldoError) as e:
        waldo.HandProfile.load(missing)
    assert str(e.value) == cli.error("hand", "show", missing)
    broken = tmp_path / "broken.json"
    broken.write_text(waldo.HandProfile().to_json().replace("88.0,", "-3.0,", 1))
    with pytest.raises(waldo.WaldoError) as e:
        waldo.HandProfile.load(broken)
    assert str(e.value) == cli.error("hand", "show", broken)


# --- recordings, joints and fingertips -----------------------------------------------


def test_tips_equal_the_commands_to_the_last_digit(cli, sim):
    rec = sim / "slide.csv"
    want = np.array([[row[f] for f in ("thumb", "index", "middle", "ring", "pinky")] for row in cli.json("tips", rec)["rows"]])
    r = waldo.read_recording(rec)
    assert r["sensors"].shape == (200, 22) and r["sensors"].dtype == np.float64
    got = waldo.tips(r["sensors"])
    assert got.shape == (200, 5, 3)
    assert np.array_equal(got, want)
    # One record gives its (5, 3); a strided (non-contiguous) array reads the same.
    assert np.array_equal(waldo.tips(r["sensors"][7]), want[7])
    assert np.array_equal(waldo.tips(r["sensors"][::2]), want[::2])
    assert np.array_equal(waldo.tips(np.asfortranarray(r["sensors"])), want)


def test_tips_under_a_profile_equal_the_commands(cli, sim, tmp_path):
    cli.run("calibrate", sim / "set/calibration.csv", "--out", tmp_path / "h.json")
    want = cli.json("tips", sim / "slide.csv", "--hand", tmp_path / "h.json")["rows"]
    got = waldo.tips(waldo.read_recording(sim / "slide.csv")["sensors"], waldo.HandProfile.load(tmp_path / "h.json"))
    assert np.array_equal(got[:, 1], np.array([r["index"] for r in want]))
    assert np.array_equal(got[:, 0], np.array([r["thumb"] for r in want]))


def test_joints_then_forward_kinematics_are_the_commands_tips(cli, sim):
    rec = sim / "slide.csv"
    want = np.array([[row[f] for f in ("thumb", "index", "middle", "ring", "pinky")] for row in cli.json("tips", rec)["rows"]])
    s = waldo.read_recording(rec)["sensors"]
    j = waldo.joints(s)
    assert j.shape == (200, 21) and np.isfinite(j).all()
    assert np.array_equal(waldo.forward_kinematics(j), want)
    assert np.array_equal(waldo.joints(s[3]), j[3])


def test_an_index_ik_solution_is_the_joints_forward_kinematics_undoes(cli):
    # `waldo ik` solves the index's joints for a tip; the module's kinematics put the tip back there.
    tip = waldo.tips(np.zeros(22))[1] + np.array([-20.0, 30.0, 0.0])
    out = cli.json("ik", "--finger", "index", "--tip", ",".join(repr(float(v)) for v in tip))
    j = np.zeros(21)
    j[5:9] = [out["abd"], out["mpj"], out["pij"], out["dij"]]
    assert np.allclose(waldo.forward_kinematics(j)[1], tip, atol=1e-9)


def test_bad_arrays_raise_value_errors():
    with pytest.raises(ValueError, match=r"\(N, 22\)"):
        waldo.tips(np.zeros((4, 21)))
    s = np.zeros((3, 22))
    s[1, 5] = np.nan
    with pytest.raises(ValueError, match="row 2, column 6"):
        waldo.tips(s)
    with pytest.raises(ValueError, match=r"\(N, 21\)"):
        waldo.forward_kinematics(np.zeros((2, 22)))


def test_a_broken_recording_raises_the_commands_message(cli, sim, tmp_path):
    lines = (sim / "slide.csv").read_text().splitlines()
    cells = lines[4].split(",")
    cells[3] = "abc"
    lines[4] = ",".join(cells)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(waldo.WaldoError) as e:
        waldo.read_recording(bad)
    assert str(e.value) == cli.error("tips", bad)
    assert "line 5" in str(e.value)


# --- calibration -----------------------------------------------------------------------


def test_calibrate_equals_the_command(cli, sim, tmp_path):
    cal = sim / "set/calibration.csv"
    report = cli.json("calibrate", cal, "--out", tmp_path / "h.json")
    del report["out"]
    profile, got = waldo.calibrate(**waldo.read_recording(cal))
    assert got == report
    assert profile == waldo.HandProfile.load(tmp_path / "h.json")
    profile.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "h.json").read_bytes()


def test_calibrate_with_the_glove_coupling_equals_the_command(cli, sim, tmp_path):
    cal = sim / "set/calibration.csv"
    report = cli.json("calibrate", cal, "--coupling", "--out", tmp_path / "h.json")
    del report["out"]
    profile, got = waldo.calibrate(**waldo.read_recording(cal), coupling=True)
    assert got == report
    assert "coupling" in got and got["coupling"]["rms_mm"] == got["rms_mm"]
    profile.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "h.json").read_bytes()


def test_calibrate_with_rods_and_options_equals_the_command(cli, sim, tmp_path):
    cal, rods = sim / "set/calibration.csv", sim / "set/separation.csv"
    report = cli.json(
        "calibrate", cal, "--rods", rods, "--method", "gains", "--fix", "thumb.L1", "--max-iterations", 30,
        "--out", tmp_path / "h.json",
    )
    del report["out"]
    a, b = waldo.read_recording(cal), waldo.read_recording(rods)
    merged = {
        "sensors": np.vstack([a["sensors"], b["sensors"]]),
        "t": np.concatenate([a["t"], b["t"]]),
        "pair": a["pair"] + b["pair"],
        "separation_mm": a["separation_mm"] + b["separation_mm"],
        "line": np.concatenate([a["line"], b["line"]]),
    }
    profile, got = waldo.calibrate(**merged, method="gains", fix=["thumb.L1"], max_iterations=30, rods_scale=True)
    assert got == report
    assert profile == waldo.HandProfile.load(tmp_path / "h.json")


def test_calibration_failures_raise_the_commands_messages(cli, sim, tmp_path):
    cal = sim / "set/calibration.csv"
    few = tmp_path / "few.csv"
    few.write_text("".join((cal.read_text().splitlines(keepends=True))[:4]))
    r = waldo.read_recording(few)
    with pytest.raises(waldo.WaldoError) as e:
        waldo.calibrate(**r)
    # The command adds which recording it was calibrating from.
    assert cli.error("calibrate", few, "--out", tmp_path / "x.json") == f"calibrating from {few}: {e.value}"
    with pytest.raises(waldo.WaldoError, match="no calibration method"):
        waldo.calibrate(**waldo.read_recording(cal), method="best")
    with pytest.raises(waldo.WaldoError) as e:
        waldo.calibrate(**waldo.read_recording(cal), fix=["thumb.L9"])
    assert str(e.value) == cli.error("calibrate", cal, "--fix", "thumb.L9", "--out", tmp_path / "x.json").replace("--fix", "fix")
    with pytest.raises(ValueError, match="pair: 3 values for 180 records"):
        waldo.calibrate(r["sensors"].repeat(60, axis=0), pair=["index"] * 3)


# --- tracking, planning, execution ---------------------------------------------------------


def assert_trajectory_is_the_files(got, path):
    """The arrays hold the numbers the command wrote, to the last digit."""
    header, rows = csv_rows(path)
    values = np.array([[float(v) for v in row] for row in rows])
    col = {name: k for k, name in enumerate(header)}
    assert np.array_equal(got["t"], values[:, col["t"]])
    assert np.array_equal(got["position"], values[:, [col["x"], col["y"], col["z"]]])
    assert np.array_equal(got["quaternion"], values[:, [col["qw"], col["qx"], col["qy"], col["qz"]]])
    contacts = [col[f"contact_{f}"] for f in ("thumb", "index", "middle", "ring", "pinky")]
    assert np.array_equal(got["contacts"], values[:, contacts] == 1.0)


@pytest.fixture(scope="module")
def tracked(cli, sim, tmp_path_factory):
    d = tmp_path_factory.mktemp("tracked")
    cli.run("calibrate", sim / "set/calibration.csv", "--out", d / "h.json")
    scene = sim / "set/demo_slide_scene.json"
    summary = cli.json("track", sim / "slide.csv", "--scene", scene, "--hand", d / "h.json", "--out", d / "traj.csv")
    return d, scene, summary


def test_track_equals_the_command(sim, tracked):
    d, scene, summary = tracked
    r = waldo.read_recording(sim / "slide.csv")
    got = waldo.track(**r, scene=scene, profile=waldo.HandProfile.load(d / "h.json"))
    assert_trajectory_is_the_files(got, d / "traj.csv")
    assert got["position"].shape == (200, 3) and got["contacts"].dtype == np.bool_
    for k in ("acquisitions", "releases", "slides"):
        assert got[k] == summary["contacts"][k]
    # Reading the file gives the same arrays, each quaternion normalised again.
    again = waldo.read_trajectory(d / "traj.csv")
    assert np.array_equal(again["position"], got["position"]) and np.array_equal(again["contacts"], got["contacts"])
    assert np.allclose(again["quaternion"], got["quaternion"], rtol=0, atol=1e-12)


def test_track_options_equal_the_commands(cli, sim, tracked, tmp_path):
    d, scene, _ = tracked
    cli.run(
        "track", sim / "slide.csv", "--scene", scene, "--hand", d / "h.json", "--out", tmp_path / "c.csv",
        "--filter", "critical", "--roll-passes", 1, "--initial-offsets", "keep", "--start-ms", 0,
    )
    got = waldo.track(
        **waldo.read_recording(sim / "slide.csv"), scene=scene, profile=waldo.HandProfile.load(d / "h.json"),
        filter="critical", roll_passes=1, initial_offsets="keep", start_ms=0.0,
    )
    assert_trajectory_is_the_files(got, tmp_path / "c.csv")


def test_tracking_failures_raise_the_commands_messages(cli, sim, tracked, tmp_path):
    d, scene, _ = tracked
    r = waldo.read_recording(sim / "slide.csv")
    out = tmp_path / "x.csv"
    with pytest.raises(waldo.WaldoError) as e:
        waldo.track(**r, scene=scene, filter_ms=-5.0)
    assert str(e.value) == cli.error("track", sim / "slide.csv", "--scene", scene, "--out", out, "--filter-ms", -5)
    with pytest.raises(waldo.WaldoError) as e:
        waldo.track(**r, scene=tmp_path / "none.json")
    assert str(e.value) == cli.error("track", sim / "slide.csv", "--scene", tmp_path / "none.json", "--out", out)
    # Time running backwards: the command names its file, both name the line.
    back = tmp_path / "back.csv"
    lines = (sim / "slide.csv").read_text().splitlines()
    header = lines[0].split(",")
    ti = header.index("t")
    cells = lines[10].split(",")
    cells[ti] = "0.0"
    lines[10] = ",".join(cells)
    back.write_text("\n".join(lines) + "\n")
    with pytest.raises(waldo.WaldoError) as e:
        waldo.track(**waldo.read_recording(back), scene=scene)
    assert cli.error("track", back, "--scene", scene, "--out", out) == f"{back}: {e.value}"
    assert str(e.value).startswith("line 11: ")


def test_plan_and_execute_equal_the_commands(cli, sim, tracked, tmp_path):
    d, scene, _ = tracked
    want = cli.json(
        "plan", d / "traj.csv", "--scene", scene, "--demo", sim / "slide.csv", "--hand", d / "h.json",
        "--out", tmp_path / "prog.json", "--squeeze", 1.5, "--priority", "x=1,y=2,rot=0.5",
    )
    r = waldo.read_recording(sim / "slide.csv")
    program, got = waldo.plan(
        waldo.read_trajectory(d / "traj.csv"), scene, r["sensors"], profile=waldo.HandProfile.load(d / "h.json"),
        squeeze_mm=1.5, priority=(1.0, 2.0, 0.5),
    )
    assert got == want
    assert program == (tmp_path / "prog.json").read_text()
    ran = cli.json("execute", tmp_path / "prog.json", "--out", tmp_path / "run.json")
    del ran["out"]
    record, summary = waldo.execute(program)
    assert summary == ran
    assert record == (tmp_path / "run.json").read_text()


def test_plan_from_tracked_arrays_runs(sim, tracked):
    d, scene, _ = tracked
    r = waldo.read_recording(sim / "slide.csv")
    h = waldo.HandProfile.load(d / "h.json")
    program, summary = waldo.plan(waldo.track(**r, scene=scene, profile=h), scene, r["sensors"], profile=h)
    assert summary["samples"] == 200 and json.loads(program)["format"].startswith("waldo-program")


def test_planning_failures_raise_the_commands_messages(cli, sim, tracked, tmp_path):
    d, scene, _ = tracked
    r = waldo.read_recording(sim / "slide.csv")
    traj = waldo.read_trajectory(d / "traj.csv")
    args = ("plan", d / "traj.csv", "--scene", scene, "--demo", sim / "slide.csv", "--out", tmp_path / "p.json")
    with pytest.raises(waldo.WaldoError) as e:
        waldo.plan(traj, scene, r["sensors"], squeeze_mm=-1.0)
    assert str(e.value) == cli.error(*args, "--squeeze", -1)
    with pytest.raises(waldo.WaldoError) as e:
        waldo.plan(traj, scene, r["sensors"], robot=str(tmp_path / "none.json"))
    assert str(e.value) == cli.error(*args, "--robot", tmp_path / "none.json")
    with pytest.raises(waldo.WaldoError, match="the program"):
        waldo.execute('{"format": "waldo-program/1"}')


# --- retargeting -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def landmarks(tmp_path_factory):
    """The first 40 frames of the real MediaPipe sequence, and their (N, 21, 3) array."""
    d = tmp_path_factory.mktemp("human")
    lines = (FIXTURES / "human/mediapipe_right_sequence.csv").read_text().splitlines()
    path = d / "seq.csv"
    path.write_text("\n".join(lines[: 1 + 40 * 21]) + "\n")
    _, rows = csv_rows(path)
    points = np.array([[float(v) for v in row[2:5]] for row in rows]).reshape(40, 21, 3)
    return path, points


@pytest.mark.parametrize("config", ["allegro_hand_right", "shadow_hand_right_dexpilot"])
def test_retarget_equals_the_command(cli, landmarks, tmp_path, config):
    path, points = landmarks
    cfg = FIXTURES / f"retargeting/{config}.yml"
    out = tmp_path / "q.csv"
    summary = cli.json("retarget", path, "--config", cfg, "--urdf-dir", FIXTURES / "robots", "--out", out)
    header, rows = csv_rows(out)
    want = np.array([[float(v) for v in row[2:]] for row in rows])
    got = waldo.retarget(points, cfg, urdf_dir=FIXTURES / "robots")
    assert got.shape == (40, len(header) - 2)
    assert np.array_equal(got, want)
    # Frame by frame through one retargeter: the same stream.
    r = waldo.Retargeter(cfg, urdf_dir=FIXTURES / "robots")
    assert r.joints == header[2:] and r.robot == summary["robot"]
    assert np.array_equal(np.array([r.retarget(p) for p in points]), want)


def test_retarget_without_the_filter_equals_the_command(cli, landmarks, tmp_path):
    path, points = landmarks
    cfg = FIXTURES / "retargeting/leap_hand_right.yml"
    out = tmp_path / "q.csv"
    cli.run("retarget", path, "--config", cfg, "--urdf-dir", FIXTURES / "robots", "--out", out, "--no-filter")
    _, rows = csv_rows(out)
    want = np.array([[float(v) for v in row[2:]] for row in rows])
    assert np.array_equal(waldo.retarget(points, cfg, urdf_dir=FIXTURES / "robots", filter=False), want)


def test_retargeting_failures_raise_the_commands_messages(cli, landmarks, tmp_path):
    path, points = landmarks
    cfg = FIXTURES / "retargeting/allegro_hand_right.yml"
    with pytest.raises(waldo.WaldoError) as e:
        waldo.Retargeter(cfg)  # its URDF is not beside the config
    assert str(e.value) == cli.error("retarget", path, "--config", cfg, "--out", tmp_path / "q.csv")
    with pytest.raises(ValueError, match=r"\(N, 21, 3\)"):
        waldo.retarget(points[:, :20], cfg, urdf_dir=FIXTURES / "robots")
    bad = points.copy()
    bad[3, 4, 1] = np.inf
    with pytest.raises(ValueError, match="frame 4, point 4"):
        waldo.retarget(bad, cfg, urdf_dir=FIXTURES / "robots")


# --- the simulated wearer ----------------------------------------------------------------------


def test_simulate_equals_the_command(cli, sim, tmp_path):
    doc = waldo.simulate(tmp_path / "py", seed=3, wearer="ideal")
    want = cli.json("simulate", "--out", tmp_path / "cli", "--seed", 3, "--wearer", "ideal")
    assert doc.pop("out") == str(tmp_path / "py") and want.pop("out") == str(tmp_path / "cli")
    assert doc == want
    for name in doc["files"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_simulate_without_imperfections_and_its_refusals(cli, tmp_path):
    doc = waldo.simulate(tmp_path / "py", seed=5, without=["drift", "reseat"])
    want = cli.json("simulate", "--out", tmp_path / "cli", "--seed", 5, "--without", "drift,reseat")
    del doc["out"], want["out"]
    assert doc == want and "drift" not in doc["imperfections"]
    with pytest.raises(waldo.WaldoError) as e:
        waldo.simulate(tmp_path / "x", without=["sweat"])
    assert "--" + str(e.value) == cli.error("simulate", "--out", tmp_path / "y", "--without", "sweat")
    with pytest.raises(waldo.WaldoError) as e:
        waldo.simulate(tmp_path / "x", wearer="tired")
    assert str(e.value).split(": ", 1)[1] in cli.error("simulate", "--out", tmp_path / "y", "--wearer", "tired")
    assert not (tmp_path / "x").exists()


# --- batches -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def manifest(cli, sim, tmp_path_factory):
    """50 recordings: cut from two simulated sets' four demonstrations at different
    lengths, calibrated on different subsets of their pinches; item 17's demonstration
    has a broken sensor field and item 33's calibration file is missing."""
    d = tmp_path_factory.mktemp("batch")
    sets = [sim / "set", d / "set4"]
    cli.run("simulate", "--out", sets[1], "--seed", 4, "--wearer", "ideal")
    demos = ["slide", "pencil", "regrasp", "sphere"]
    rows = ["name,calibration,demo,scene"]
    for i in range(50):
        s = sets[i % 2]
        demo = demos[(i // 2) % 4]
        lines = (s / f"demo_{demo}.csv").read_text().splitlines()
        keep = lines[: 1 + 60 + 2 * i]
        if i == 17:
            cells = keep[20].split(",")
            cells[5] = "1.2.3"
            keep[20] = ",".join(cells)
        (d / f"demo{i}.csv").write_text("\n".join(keep) + "\n")
        cal = (s / "calibration.csv").read_text().splitlines()
        (d / f"cal{i}.csv").write_text("\n".join([cal[0]] + cal[1 + i % 3 :: 3]) + "\n")
        calibration = "missing.csv" if i == 33 else f"cal{i}.csv"
        scene = f"{s.name}/demo_{demo}_scene.json" if s.parent == d else str(s / f"demo_{demo}_scene.json")
        rows.append(f"item{i},{calibration},demo{i}.csv,{scene}")
    (d / "manifest.csv").write_text("\n".join(rows) + "\n")
    return d / "manifest.csv"


def test_a_batch_of_50_with_two_broken_equals_the_command(cli, manifest, tmp_path):
    p = cli.run("batch", manifest, "--out", tmp_path / "cli", "--json", check=False)
    assert p.returncode == 1
    assert p.stderr.strip().splitlines()[-1].startswith("error: 2 of 50 items failed (item17, item33)")
    want = json.loads(p.stdout)
    assert (want["ok"], want["failed"]) == (48, 2)
    got = waldo.batch(manifest, tmp_path / "py", jobs=2)
    assert len(got) == 50 and [o["name"] for o in got] == [f"item{i}" for i in range(50)]
    failed = [o["name"] for o in got if not o["ok"]]
    assert failed == ["item17", "item33"]
    assert "demo17.csv" in got[17]["error"] and "line 21" in got[17]["error"]
    assert "missing.csv" in got[33]["error"]
    for g, w in zip(got, want["items"]):
        g_files, w_files = g.pop("files"), w.pop("files")
        assert g == w
        if g["ok"]:
            for k in ("hand", "trajectory", "program"):
                with open(g_files[k], "rb") as a, open(w_files[k], "rb") as b:
                    assert a.read() == b.read(), (g["name"], k)


def test_a_batch_item_is_what_the_commands_give_in_turn(cli, manifest, tmp_path):
    d = manifest.parent
    # Item 3: the pencil of the seed-4 set.
    one = waldo.run_item("one", d / "cal3.csv", d / "demo3.csv", d / "set4/demo_pencil_scene.json", tmp_path)
    assert one["ok"], one["error"]
    cli.run("calibrate", d / "cal3.csv", "--out", tmp_path / "h.json")
    cli.run("track", d / "demo3.csv", "--scene", d / "set4/demo_pencil_scene.json", "--hand", tmp_path / "h.json", "--out", tmp_path / "t.csv")
    plan = cli.json(
        "plan", tmp_path / "t.csv", "--scene", d / "set4/demo_pencil_scene.json", "--demo", d / "demo3.csv",
        "--hand", tmp_path / "h.json", "--out", tmp_path / "p.json",
    )
    assert one["plan"] == plan
    assert (tmp_path / "one_program.json").read_bytes() == (tmp_path / "p.json").read_bytes()
    assert (tmp_path / "one_hand.json").read_bytes() == (tmp_path / "h.json").read_bytes()
    bad = waldo.run_item("bad", d / "none.csv", d / "demo3.csv", d / "set4/demo_pencil_scene.json", tmp_path)
    assert not bad["ok"] and "none.csv" in bad["error"]


def test_a_bad_manifest_raises_the_commands_message(cli, tmp_path):
    m = tmp_path / "m.csv"
    m.write_text("name,calibration,demo\na,b,c\n")
    with pytest.raises(waldo.WaldoError) as e:
        waldo.batch(m, tmp_path / "out")
    assert str(e.value) == cli.error("batch", m, "--out", tmp_path / "out")


# --- threads -------------------------------------------------------------------------------------


def test_long_work_lets_other_python_threads_run(tmp_path):
    """While a simulation runs in one thread the main thread keeps running: the call
    released the GIL (holding it, the main thread would stall for the whole call)."""
    import threading
    import time

    done = []
    worker = threading.Thread(target=lambda: done.append(waldo.simulate(tmp_path / "set", seed=2, wearer="ideal")))
    start = time.perf_counter()
    worker.start()
    last, longest = time.perf_counter(), 0.0
    while worker.is_alive():
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
        sum(range(100))
    worker.join()
    took = time.perf_counter() - start
    assert done and took > 0.2
    assert longest < 0.25 * took, (longest, took)
