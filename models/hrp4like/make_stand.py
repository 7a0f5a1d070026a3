"""Compute the `stand` keyframe of the HRP-4-like model and write it into scene.xml.

The pose: torso upright, arms down beside the body (shoulder roll 0.1 rad outwards, elbow -0.3 rad),
both soles flat on the floor at y = +-FOOT_Y [m] with their centres at x = 0, and the whole-body CoM at
x = 0 (over the centre of the feet), y = 0 and height COM_HEIGHT [m] above the floor. Unknowns: base x, base z
and the 12 leg joints; 14 equations (two sole poses, CoM x and z), solved by Newton iterations with a
finite-difference Jacobian on MuJoCo's kinematics. The soles are placed at the depth at which the soft sole
contact carries the robot's weight (measured by simulation, ~0.02 mm), so the keyframe starts at rest.

ctrl is the joint position plus the static sag of the position actuators (tau / kp, found by a few settle
iterations): with these targets the actuators hold exactly the keyframe's joint positions under gravity.

Run: ``python models/hrp4like/make_stand.py`` (rewrites the block between the ``stand`` markers).
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
COM_HEIGHT = 0.72  # [m]
FOOT_Y = 0.09  # [m], lateral distance between sole centres 2 * FOOT_Y
ARMS = {"left_shoulder_roll": 0.1, "right_shoulder_roll": -0.1, "left_elbow": -0.3, "right_elbow": -0.3}
LEG = [
    f"{s}_{j}"
    for s in ("left", "right")
    for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
]


def _residual(model: mujoco.MjModel, data: mujoco.MjData, x: np.ndarray, sink: float) -> np.ndarray:
    qadr = [model.jnt_qposadr[model.joint(j).id] for j in LEG]
    data.qpos[0] = x[0]
    data.qpos[2] = x[1]
    data.qpos[qadr] = x[2:]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    res = []
    for side, y in (("left", FOOT_Y), ("right", -FOOT_Y)):
        site = model.site(f"{side}_sole").id
        res.append(data.site_xpos[site] - np.array([0.0, y, -sink]))
        r = data.site_xmat[site].reshape(3, 3)
        res.append(0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]))
    com = data.subtree_com[1]
    res.append(np.array([com[0], com[2] - COM_HEIGHT]))
    return np.concatenate(res)


def solve(model: mujoco.MjModel, sink: float = 0.0) -> np.ndarray:
    """Return the stand qpos [m, rad] for the given sole sink depth [m]."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    for name, value in ARMS.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    x = np.zeros(14)
    x[1] = COM_HEIGHT + 0.07
    x[2:] = np.tile([0.0, 0.0, -0.5, 1.0, -0.5, 0.0], 2)
    for _ in range(50):
        r = _residual(model, data, x, sink)
        if np.linalg.norm(r) < 1e-12:
            break
        jac = np.empty((r.size, x.size))
        for i in range(x.size):
            dx = np.zeros_like(x)
            dx[i] = 1e-7
            jac[:, i] = (_residual(model, data, x + dx, sink) - r) / 1e-7
        x = x - np.linalg.lstsq(jac, r, rcond=None)[0]
    else:
        raise RuntimeError(f"stand pose did not converge: residual {np.linalg.norm(r):.2e}")
    _residual(model, data, x, sink)
    return data.qpos.copy()


def joint_positions(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Joint positions [rad] of qpos in actuator order."""
    return np.array([qpos[model.jnt_qposadr[j]] for j in model.actuator_trnid[:, 0]])


def settle(model: mujoco.MjModel, qpos: np.ndarray, ctrl: np.ndarray, seconds: float = 3.0) -> mujoco.MjData:
    """Simulate standing from qpos with the given position targets; return the final data."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.ctrl[:] = ctrl
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return data


def sink_depth(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """How far [m] the soles sink into the floor."""
    heights = [data.site_xpos[model.site(f"{side}_sole").id][2] for side in ("left", "right")]
    return -0.5 * (heights[0] + heights[1])


def holding_ctrl(model: mujoco.MjModel, qpos: np.ndarray, iterations: int = 4) -> np.ndarray:
    """Position targets [rad] with which the actuators hold qpos statically: q + tau / kp.

    tau [N m] is the actuator force once the robot has settled; a few fixed-point iterations make the
    settled pose equal qpos (the offsets are the proportional controllers' static sag).
    """
    q = joint_positions(model, qpos)
    kp = model.actuator_gainprm[:, 0]
    ctrl = q.copy()
    for _ in range(iterations):
        data = settle(model, qpos, ctrl, 2.0)
        ctrl = q + data.actuator_force / kp
    return ctrl


def _fmt(values: np.ndarray) -> str:
    return " ".join(f"{v:.6f}".rstrip("0").rstrip(".") if abs(v) > 5e-7 else "0" for v in values)


def main() -> None:
    """Solve the pose, measure the contact depth, solve again, and write the keyframe into scene.xml."""
    model = mujoco.MjModel.from_xml_path(str(HERE / "scene.xml"))
    qpos = solve(model, 0.0)
    ctrl = holding_ctrl(model, qpos)
    sink = sink_depth(model, settle(model, qpos, ctrl))
    qpos = solve(model, sink)
    ctrl = holding_ctrl(model, qpos)
    block = (
        "  <!-- stand: generated by make_stand.py -->\n  <keyframe>\n"
        f'    <key name="stand"\n      qpos="{_fmt(qpos)}"\n      ctrl="{_fmt(ctrl)}"/>\n'
        "  </keyframe>\n  <!-- end stand -->"
    )
    scene = HERE / "scene.xml"
    text = scene.read_text()
    pattern = r"  <!-- stand: generated by make_stand.py -->.*<!-- end stand -->"
    text = re.sub(pattern, block, text, flags=re.S)
    scene.write_text(text)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    offset = ctrl - joint_positions(model, qpos)
    print(
        f"sink {sink * 1e3:.3f} mm, CoM {data.subtree_com[1]}, base z {qpos[2]:.4f} m, "
        f"largest ctrl offset {np.abs(offset).max():.4f} rad"
    )


if __name__ == "__main__":
    main()
