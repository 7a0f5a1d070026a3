"""The rerun recording: written batched by a short episode, read back with rerun's own reader."""

from __future__ import annotations

import numpy as np
import pytest
from rerun.chunk import RrdReader

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant
from sim.recording import SERIES, Recorder, Shape, default_blueprint

ENTITIES = {
    "/sim/com",
    "/sim/zmp_measured",
    "/sim/support_polygon",
    "/sim/wrench",
    "/wpg/com",
    "/wpg/zmp_planned",
    "/wpg/footsteps",
    "/sim/robot/com",
    "/sim/robot/left_foot",
    "/sim/robot/right_foot",
    *(f"/plots/{name}" for name in SERIES),
}


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "recording.rrd"
    run = compose_run(["plant=lipm", "scenario=fig1a", "scenario.duration=3"])
    recorder = Recorder(path, "file", sole_half=[0.112, 0.065])
    Loop(make_plant(run), run.wpg, run.scenario, recorder).run()
    recorder.close()
    return path


def _times(path, entity: str) -> np.ndarray:
    """Times [s] of the temporal rows of ``entity``."""
    out = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path == entity and not chunk.is_static:
            out.append(chunk.to_record_batch().column("time").cast("int64").to_numpy() * 1e-9)
    return np.sort(np.concatenate(out)) if out else np.zeros(0)


def test_entities_and_blueprint(recording):
    reader = RrdReader(recording)
    assert ENTITIES <= set(reader.store().schema().entity_paths())
    assert len(reader.blueprints()) == 1


def test_time_range(recording):
    t = _times(recording, "/plots/com_x")
    assert len(t) == 600  # 3 s at the 5 ms control period
    assert t[0] == pytest.approx(0.0) and t[-1] == pytest.approx(2.995)
    steps = _times(recording, "/wpg/footsteps")
    assert len(steps) == 30 and steps[-1] == pytest.approx(2.9)  # one footstep plan per WPG tick


def test_batched_chunks(recording):
    # Batched: a handful of chunks per entity, not one per sample.
    counts: dict[str, int] = {}
    for chunk in RrdReader(recording).stream():
        counts[chunk.entity_path] = counts.get(chunk.entity_path, 0) + 1
    assert max(counts.values()) <= 4


def test_none_mode_records_nothing(tmp_path):
    recorder = Recorder(tmp_path / "x.rrd", "none")
    recorder.log_bodies({"com": [Shape("com", "sphere", (0.05,))]})
    recorder.close()
    assert not recorder.enabled and not (tmp_path / "x.rrd").exists()


def test_live_server_refuses_non_loopback(tmp_path):
    with pytest.raises(ValueError, match="loopback only"):
        Recorder(tmp_path / "x.rrd", "live", host="0.0.0.0")


def test_live_server_binds_loopback(tmp_path):
    import socket

    with socket.socket() as s:  # a free port
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    recorder = Recorder(tmp_path / "x.rrd", "live", port=port)
    try:
        assert recorder.uri is not None and "127.0.0.1" in recorder.uri
        with socket.create_connection(("127.0.0.1", port), timeout=2):
            pass
        # Listening sockets on that port (/proc/net/tcp: local address hex, state 0A = LISTEN): loopback only.
        listening = [
            line.split()[1].split(":")[0]
            for line in open("/proc/net/tcp").read().splitlines()[1:]
            if line.split()[1].endswith(f":{port:04X}") and line.split()[3] == "0A"
        ]
        assert listening == ["0100007F"]
    finally:
        recorder.close()
        recorder.disconnect()


def test_mujoco_cli_run_writes_the_robot_the_metrics_and_a_still(tmp_path):
    """`cowalk` on MuJoCo, end to end: the robot's geoms with their poses in the recording, the metrics
    contract, and the offscreen still of the robot."""
    import json
    import subprocess
    import sys

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "sim.app", "scenario=walk_forward", "scenario.duration=2", "viz.rate=200"]
    cmd.append(f"hydra.run.dir={out}")
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["plant"] == "mujoco" and not metrics["fell"] and metrics["duration_s"] == pytest.approx(2.0)
    assert metrics["ik_tick_ms"]["median"] > 0.0
    paths = RrdReader(out / "recording.rrd").store().schema().entity_paths()
    bodies = [p for p in paths if p.startswith("/sim/robot/") and p.count("/") == 3]
    shapes = [p for p in paths if p.startswith("/sim/robot/") and p.count("/") == 4]
    assert len(shapes) >= 20 and len(bodies) >= 10  # the visual geoms of models/hrp4like, on their bodies
    for body in (bodies[0], bodies[-1]):
        t = _times(out / "recording.rrd", body)
        assert len(t) == 400 and t[0] == pytest.approx(0.005) and t[-1] == pytest.approx(2.0)  # after each 5 ms step
    assert (out / "plots" / "robot.png").stat().st_size > 10_000


def test_mujoco_shapes_composed_with_their_bodies_are_the_geoms():
    """What the viewer draws: each shape's pose in its body frame, composed with the body pose the rows carry
    (MuJoCo's xpos, xquat), is the geom's pose in the simulator."""
    import mujoco

    class Shapes:
        def log_bodies(self, bodies):
            self.bodies = bodies

    plant = make_plant(compose_run(["scenario=walk_forward"]))
    plant.start()
    shapes = Shapes()
    plant.log_geometry(shapes)
    m, d = plant.world.model, plant.world.data
    d.qpos[3:7] = [0.9, 0.1, -0.2, 0.3] / np.linalg.norm([0.9, 0.1, -0.2, 0.3])
    d.qpos[7:] += 0.1
    mujoco.mj_kinematics(m, d)
    names = list(shapes.bodies)
    assert [plant.world.body_names[b] for b in plant._logged_bodies] == names  # the rows' body order
    checked = 0
    for body, carried in shapes.bodies.items():
        b = names.index(body)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, d.xquat[plant._logged_bodies[b]])
        for shape in carried:
            g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, shape.name)
            if g < 0:
                g = int(shape.name.removeprefix("geom"))
            x, y, z, w = shape.quaternion
            local = np.empty(9)
            mujoco.mju_quat2Mat(local, np.array([w, x, y, z]))
            position = d.xpos[plant._logged_bodies[b]] + rot.reshape(3, 3) @ np.array(shape.position)
            np.testing.assert_allclose(position, d.geom_xpos[g], atol=1e-12)
            orientation = rot.reshape(3, 3) @ local.reshape(3, 3)
            np.testing.assert_allclose(orientation, d.geom_xmat[g].reshape(3, 3), atol=1e-12)
            checked += 1
    assert checked >= 20


def test_support_polygon_is_logged_where_it_changes(tmp_path):
    """Double support, the left sole lifts off at 0.05 s, a 0.3 mm slip of the right sole (that stays on the
    same point of the 1 mm grid) at 0.09 s, the left sole lands 0.2 m ahead at 0.125 s: the polygon is logged at
    the first row and at the two changes, across two flushes."""
    from sim.plant import Rows

    def rows(t: np.ndarray) -> Rows:
        r = Rows.zeros(t)
        r.feet[:, 0] = [0.0, 0.09, 0.0]
        r.feet[:, 1] = [0.0, -0.09, 0.0]
        r.feet[t >= 0.09, 1, 0] = 0.0003
        r.feet[t >= 0.125, 0, 0] = 0.2
        r.contact[:] = True
        r.contact[(t >= 0.05) & (t < 0.125), 0] = False
        return r

    recorder = Recorder(tmp_path / "p.rrd", "file")
    for part in (np.arange(0, 20), np.arange(20, 40)):
        recorder.add_rows(rows(0.005 * part))
        recorder.flush()
    recorder.close()
    np.testing.assert_allclose(_times(tmp_path / "p.rrd", "/sim/support_polygon"), [0.0, 0.05, 0.125])


@pytest.mark.parametrize(
    "scenario, plans", [("fig1a", False), ("fig2_follower", False), ("fig3_leader", True), ("fig5_switch", True)]
)
def test_wrench_reference_view_only_for_a_wpg_that_plans_a_wrench(scenario, plans):
    run = compose_run(["plant=lipm", f"scenario={scenario}"])
    assert run.scenario.plans_wrench is plans
    views = [view.name for view in default_blueprint(run.scenario.plans_wrench).root_container.contents[1].contents]
    assert views == ["x [m]", "y [m]", "force [N]", "torque [N m]", *(["wrench reference [N, N m]"] if plans else [])]
