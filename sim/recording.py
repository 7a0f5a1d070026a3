"""Rerun recording of an episode, batched: rows accumulate and go out with ``send_columns`` in chunks.

Entity paths (timeline ``time``, seconds):
- ``sim/com``, ``sim/zmp_measured``, ``sim/wrench`` (force and torque arrows at the CoM): what the plant did;
  ``sim/support_polygon``: the hull of the soles on the ground, logged when it changes;
- ``wpg/com``, ``wpg/zmp_planned``: the plan sampled at the same rows; ``wpg/footsteps``: the planned steps
  of each WPG tick;
- ``sim/robot/<body>``: the robot's bodies, moved by per-row transforms (``Rows.extra["body_translation"]``
  (n, b, 3) and ``["body_quaternion"]`` (n, b, 4) xyzw), carrying their shapes ``sim/robot/<body>/<shape>``
  (static, :meth:`Recorder.log_bodies`);
- ``plots/<quantity>``: time series (com_x, zmp_measured_x, zmp_planned_x, ..., force_x, torque_y, ...);
- collaboration (only at the rows that have them): ``wpg/com_reference`` (the leader's CoM reference, a point
  per row, and ``plots/com_reference_x`` / ``_y``), ``wpg/wrench_reference`` (force and torque arrows at the CoM,
  and ``plots/wrench_reference_fx`` ... ``_ny``: what the hands must realise, eq. 27-30).

Sinks: ``file`` writes the .rrd; ``live`` also hosts a gRPC server bound to 127.0.0.1 (never all
interfaces); ``none`` records nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .metrics import support_polygon
from .plant import Rows

TIME = "time"
FORCE_SCALE = 0.002  # arrow length per newton [m/N]
TORQUE_SCALE = 0.004  # arrow length per newton metre [m/(N m)]
CHUNK_ROWS = 4000  # rows queued at most
CHUNK_SECONDS = 30.0  # [s] simulated time queued at most: as long in a 1-minute run as in an hour (each flush adds
# ~50 chunks to the .rrd footer's manifest, which rerun keeps in memory until the end: ~2 kB each, ~10 MB an hour)
POLYGON_RESOLUTION = 1e-3  # grid [m, rad] on which sole poses are compared to redraw the support polygon

POINTS = {  # entity: (radius [m], colour) of its point
    "sim/com": (0.03, (230, 120, 40)),
    "wpg/com": (0.02, (60, 90, 220)),
    "sim/zmp_measured": (0.015, (40, 160, 60)),
    "wpg/zmp_planned": (0.015, (60, 90, 220)),
    "wpg/com_reference": (0.02, (150, 60, 200)),
    "sim/partner/grip": (0.04, (200, 40, 160)),
}

SERIES = {  # plots/<name>: (Rows attribute, column, colour)
    "com_x": ("com", 0, (230, 120, 40)),
    "com_y": ("com", 1, (230, 120, 40)),
    "zmp_measured_x": ("zmp_measured", 0, (40, 160, 60)),
    "zmp_measured_y": ("zmp_measured", 1, (40, 160, 60)),
    "zmp_planned_x": ("zmp_planned", 0, (60, 90, 220)),
    "zmp_planned_y": ("zmp_planned", 1, (60, 90, 220)),
    "force_x": ("wrench", 0, (220, 40, 40)),
    "force_y": ("wrench", 1, (40, 160, 60)),
    "force_z": ("wrench", 2, (60, 90, 220)),
    "torque_x": ("wrench", 3, (220, 40, 40)),
    "torque_y": ("wrench", 4, (40, 160, 60)),
    "torque_z": ("wrench", 5, (60, 90, 220)),
}

REFERENCE_SERIES = {  # plots/<name>: (Rows attribute, column, colour), sent at the rows where it is finite
    "com_reference_x": ("com_reference", 0, (150, 60, 200)),
    "com_reference_y": ("com_reference", 1, (150, 60, 200)),
    "wrench_reference_fx": ("wrench_reference", 0, (220, 40, 40)),
    "wrench_reference_fy": ("wrench_reference", 1, (40, 160, 60)),
    "wrench_reference_nx": ("wrench_reference", 3, (220, 120, 40)),
    "wrench_reference_ny": ("wrench_reference", 4, (60, 160, 160)),
}


EYE_POSITION = (2.4, -2.4, 1.6)  # [m] the 3-D view's eye, from the robot's start: the whole robot, its footsteps
EYE_TARGET = (0.0, 0.0, 0.5)  # [m] and the wrench arrows in view; the eye then follows the CoM


def default_blueprint(wrench_reference: bool = True) -> rrb.Blueprint:
    """3-D view on the left, framing the whole robot, its footsteps and the wrench arrows (EYE_POSITION, following
    the CoM); x, y and wrench time series on the right, and the planned wrench reference's if
    ``wrench_reference`` (a WPG that plans none leaves that view empty)."""

    def series(name: str, keys: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin="/plots", contents=[f"/plots/{k}" for k in keys])

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="robot",
                origin="/",
                contents=["/sim/**", "/wpg/**"],
                eye_controls=rrb.EyeControls3D(
                    position=EYE_POSITION, look_target=EYE_TARGET, eye_up=(0.0, 0.0, 1.0), tracking_entity="/sim/com"
                ),
            ),
            rrb.Vertical(
                series("x [m]", ["com_x", "zmp_measured_x", "zmp_planned_x", "com_reference_x"]),
                series("y [m]", ["com_y", "zmp_measured_y", "zmp_planned_y", "com_reference_y"]),
                series("force [N]", ["force_x", "force_y", "force_z"]),
                series("torque [N m]", ["torque_x", "torque_y", "torque_z"]),
                *(
                    [series("wrench reference [N, N m]", [k for k in REFERENCE_SERIES if k.startswith("wrench")])]
                    if wrench_reference
                    else []
                ),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


SHAPES = ("sphere", "box", "capsule", "cylinder")


@dataclass(frozen=True)
class Shape:
    """A solid shape carried by a body, for the recording.

    Attributes:
        name: its name under the body's entity.
        kind: one of SHAPES.
        size: ("sphere") [radius], ("box") [hx, hy, hz], ("capsule", "cylinder") [length, radius] [m], along z.
        colour: RGB (0-255), or None for the viewer's default.
        position: (3,) [m] and ``quaternion`` (4,) xyzw: its pose in the body frame; None: the body frame.
    """

    name: str
    kind: str
    size: tuple[float, ...]
    colour: tuple[int, int, int] | None = None
    position: tuple[float, float, float] | None = None
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def __post_init__(self):
        if self.kind not in SHAPES:
            raise ValueError(f"unknown body shape {self.kind!r}; valid shapes: {', '.join(SHAPES)}")

    def archetype(self):
        """The rerun archetype that draws it."""
        colour = None if self.colour is None else [self.colour]
        size = list(self.size)
        if self.kind == "sphere":
            return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=colour, fill_mode="solid")
        if self.kind == "box":
            return rr.Boxes3D(half_sizes=[size], colors=colour, fill_mode="solid")
        if self.kind == "capsule":
            return rr.Capsules3D(
                lengths=[size[0]], radii=[size[1]], colors=colour, translations=[[0.0, 0.0, -size[0] / 2.0]]
            )
        return rr.Cylinders3D(lengths=[size[0]], radii=[size[1]], colors=colour, fill_mode="solid")


class Recorder:
    """Batched rerun logging of one episode.

    Args:
        path: the .rrd file to write (mode ``file`` or ``live``).
        mode: "file", "live" or "none".
        host: address the live gRPC server binds to; must be a loopback address.
        port: its port.
        sole_half: (2,) sole half-size [m] (support polygon, footstep boxes).
        com_height: CoM height drawn for the planned CoM [m].
        rate: rows per simulated second sent [Hz] (the first row of each 1 / rate interval); None: every row.
            The recording grows by about 1.7 kB per row on MuJoCo (the body transforms).
        wrench_reference: the blueprint has a view of the planned wrench reference (the WPG plans one).
    """

    def __init__(
        self,
        path: Path | None,
        mode: str = "file",
        *,
        host: str = "127.0.0.1",
        port: int = 9876,
        sole_half=(0.112, 0.065),
        com_height: float = 0.72,
        rate: float | None = None,
        wrench_reference: bool = True,
    ) -> None:
        self.mode = mode
        self.rate = rate
        self._last_slot = -1  # the 1 / rate interval of the last row sent
        self.sole_half = np.asarray(sole_half, dtype=float)
        self.com_height = float(com_height)
        self.uri: str | None = None
        self.bodies: tuple[str, ...] = ()
        self._rows: list[Rows] = []
        self._queued = 0  # rows in self._rows
        self._steps: list[tuple[float, np.ndarray, np.ndarray]] = []  # (t, centres (k, 2), yaws (k,))
        self._polygon_key: np.ndarray | None = None  # contacts and rounded soles of the last polygon sent
        self.rec: rr.RecordingStream | None = None
        if mode == "none":
            return
        if host not in ("127.0.0.1", "localhost", "::1"):
            raise ValueError(f"the live viewer binds to loopback only; valid hosts: 127.0.0.1, ::1, got {host!r}")
        self.rec = rr.RecordingStream("cowalk")
        sinks: list = [rr.FileSink(str(path))]
        if mode == "live":
            server = rr.GrpcServerSink(bind_ip=host, port=port)
            self.uri = server.uri
            sinks.append(server)
        self.rec.set_sinks(*sinks, default_blueprint=default_blueprint(wrench_reference))
        for name, (_, _, colour) in {**SERIES, **REFERENCE_SERIES}.items():
            self.rec.log(f"plots/{name}", rr.SeriesLines(colors=[colour], names=[name]), static=True)
        for entity, (radius, colour) in POINTS.items():  # the styles, once; the positions come per row
            self.rec.log(entity, rr.Points3D.from_fields(radii=[radius], colors=[colour]), static=True)
        for entity in ("sim/wrench", "wpg/wrench_reference"):
            self.rec.log(entity, rr.Arrows3D.from_fields(colors=[(220, 40, 40), (150, 60, 200)]), static=True)
        self.rec.log("wpg/footsteps", rr.Boxes3D.from_fields(colors=[(60, 90, 220)]), static=True)

    @property
    def enabled(self) -> bool:
        """False for mode "none"."""
        return self.rec is not None

    # --- geometry hook ---------------------------------------------------------------------------
    def log_bodies(self, bodies: dict[str, list[Shape]]) -> None:
        """Log the moving bodies' shapes once, as static geometry under ``sim/robot/<body>/<shape>``.

        Args:
            bodies: per body name, in the order of the per-row transforms, the shapes it carries.
        """
        self.bodies = tuple(bodies)
        if not self.enabled:
            return
        for body, shapes in bodies.items():
            for shape in shapes:
                path = f"sim/robot/{body}/{shape.name}"
                self.rec.log(path, shape.archetype(), static=True)
                if shape.position is not None:
                    self.rec.log(
                        path, rr.Transform3D(translation=shape.position, quaternion=shape.quaternion), static=True
                    )

    # --- accumulation ----------------------------------------------------------------------------
    def add_rows(self, rows: Rows) -> None:
        """Queue the rows of one period; what is queued is sent first when they would make it more than CHUNK_ROWS
        rows or more than CHUNK_SECONDS of simulated time, and at :meth:`flush`."""
        if not self.enabled:
            return
        if self.rate is not None:
            rows = self._decimated(rows)
        if not len(rows):
            return
        if self._rows and (self._queued + len(rows) > CHUNK_ROWS or rows.t[-1] - self._rows[0].t[0] > CHUNK_SECONDS):
            self.flush()
        self._rows.append(rows)
        self._queued += len(rows)

    def _decimated(self, rows: Rows) -> Rows:
        """The first row of each 1 / rate interval not sent yet."""
        slots = np.floor(rows.t * self.rate + 1e-9).astype(np.int64)
        keep = np.flatnonzero(slots > np.concatenate([[self._last_slot], slots[:-1]]))
        if len(slots):
            self._last_slot = max(self._last_slot, int(slots[-1]))
        return rows.take(keep)

    def add_plan(self, t: float, plan) -> None:
        """Queue the planned footsteps of the tick at t [s]."""
        if not self.enabled or plan is None:
            return
        centres = np.array([s.target.position for s in plan.steps]).reshape(-1, 2)
        yaws = np.array([s.target.yaw for s in plan.steps], dtype=float)
        self._steps.append((t, centres, yaws))

    # --- sending ---------------------------------------------------------------------------------
    def flush(self) -> None:
        """Send everything queued, one ``send_columns`` per entity."""
        if not self.enabled:
            return
        if self._rows:
            self._send_rows(Rows.concatenate(self._rows))
            self._rows, self._queued = [], 0
        if self._steps:
            self._send_steps()
            self._steps = []

    def _send_rows(self, rows: Rows) -> None:
        n = len(rows)
        send = self.rec.send_columns
        index = [rr.TimeColumn(TIME, duration=rows.t)]
        ground = np.zeros((n, 1))

        def points(entity: str, positions: np.ndarray) -> None:  # their radius and colour are static (POINTS)
            send(entity, indexes=index, columns=rr.Points3D.columns(positions=positions))

        points("sim/com", rows.com)
        points("wpg/com", np.hstack([rows.com_planned, np.full((n, 1), self.com_height)]))
        points("sim/zmp_measured", np.hstack([rows.zmp_measured, ground]))
        points("wpg/zmp_planned", np.hstack([rows.zmp_planned, ground]))
        self._send_support_polygons(rows)
        send("sim/wrench", indexes=index, columns=_wrench_arrows(rows.wrench, rows.com))
        for name, (attr, col, _) in SERIES.items():
            send(
                f"plots/{name}",
                indexes=index,
                columns=rr.Scalars.columns(scalars=getattr(rows, attr)[:, col]),
            )
        self._send_references(rows)
        self._send_partner(rows)
        translation = rows.extra.get("body_translation")
        quaternion = rows.extra.get("body_quaternion")
        if translation is not None and self.bodies:
            for b, name in enumerate(self.bodies):
                send(
                    f"sim/robot/{name}",
                    indexes=index,
                    columns=rr.Transform3D.columns(translation=translation[:, b], quaternion=quaternion[:, b]),
                )

    def _send_partner(self, rows: Rows) -> None:
        """The partner's grip (a point), the force it applies there (an arrow) and the wrists' horizontal force
        (a series), when the rows have a partner (MuJoCo); a carried table is one of the bodies."""
        grip = rows.extra.get("partner_grip")
        if grip is None:
            return
        send, index = self.rec.send_columns, [rr.TimeColumn(TIME, duration=rows.t)]
        send("sim/partner/grip", indexes=index, columns=rr.Points3D.columns(positions=grip))
        columns = rr.Arrows3D.columns(vectors=rows.interaction * FORCE_SCALE, origins=grip)
        send("sim/partner/force", indexes=index, columns=columns)
        force = np.linalg.norm(rows.hand_wrench[:, :2], axis=1)
        send("plots/interaction_force", indexes=index, columns=rr.Scalars.columns(scalars=force))

    def _send_references(self, rows: Rows) -> None:
        """The leader's CoM reference and the wrench reference, at the rows that have them (none for the standard
        and baseline formulations): one ``send_columns`` per entity."""
        send = self.rec.send_columns
        for attr, entity in (("com_reference", "wpg/com_reference"), ("wrench_reference", "wpg/wrench_reference")):
            values = getattr(rows, attr)
            at = np.isfinite(values[:, 0])
            if not at.any():
                continue
            k = int(at.sum())
            index = [rr.TimeColumn(TIME, duration=rows.t[at])]
            if attr == "com_reference":
                positions = np.hstack([values[at], np.full((k, 1), self.com_height)])
                send(entity, indexes=index, columns=rr.Points3D.columns(positions=positions))
            else:
                send(entity, indexes=index, columns=_wrench_arrows(values[at], rows.com[at]))
            for name, (series_attr, col, _) in REFERENCE_SERIES.items():
                if series_attr == attr:
                    send(f"plots/{name}", indexes=index, columns=rr.Scalars.columns(scalars=values[at, col]))

    def _send_support_polygons(self, rows: Rows) -> None:
        """The support polygon at the rows where it changes: a sole lands or lifts off, or the pose of a sole on
        the ground, rounded to POLYGON_RESOLUTION, changes (so a drift of less than that may or may not redraw
        it); the viewer shows the latest one in between."""
        n = len(rows)
        on_ground = rows.contact[:, :, None]
        keys = np.concatenate(
            [rows.contact, np.where(on_ground, np.round(rows.feet / POLYGON_RESOLUTION), 0.0).reshape(n, 6)], axis=1
        )
        previous = np.vstack([self._polygon_key if self._polygon_key is not None else np.full(8, np.nan), keys[:-1]])
        changed = np.flatnonzero((keys != previous).any(axis=1))
        if len(changed) == 0:
            return
        self._polygon_key = keys[-1]
        strips = []
        for i in changed:
            poly = support_polygon(rows.feet[i], rows.contact[i], self.sole_half)
            poly = np.vstack([poly, poly[:1]]) if len(poly) else np.zeros((0, 2))
            strips.append(np.hstack([poly, np.full((len(poly), 1), 0.002)]))
        self.rec.send_columns(
            "sim/support_polygon",
            indexes=[rr.TimeColumn(TIME, duration=rows.t[changed])],
            columns=rr.LineStrips3D.columns(strips=strips).partition(np.ones(len(changed), dtype=int)),
        )

    def _send_steps(self) -> None:
        times = np.array([s[0] for s in self._steps])
        counts = np.array([len(s[1]) for s in self._steps])
        centres = np.vstack([s[1] for s in self._steps])
        yaws = np.concatenate([s[2] for s in self._steps])
        k = len(yaws)
        quats = np.zeros((k, 4))
        quats[:, 2], quats[:, 3] = np.sin(yaws / 2.0), np.cos(yaws / 2.0)
        self.rec.send_columns(
            "wpg/footsteps",
            indexes=[rr.TimeColumn(TIME, duration=times)],
            columns=rr.Boxes3D.columns(  # half sizes, the required component, give the number of boxes
                centers=np.hstack([centres, np.full((k, 1), 0.005)]),
                half_sizes=np.tile([*self.sole_half, 0.005], (k, 1)),
                quaternions=quats,
            ).partition(counts),  # colour: static
        )

    def close(self) -> None:
        """Flush and close the sinks (the file is complete afterwards)."""
        if not self.enabled:
            return
        self.flush()
        self.rec.flush()
        if self.mode != "live":
            self.rec.disconnect()

    def disconnect(self) -> None:
        """Stop serving (live mode)."""
        if self.rec is not None:
            self.rec.disconnect()


def _wrench_arrows(wrench: np.ndarray, com: np.ndarray):
    """The arrows of wrenches (n, 6) at the CoMs (n, 3): per row, the force (FORCE_SCALE) and the torque
    (TORQUE_SCALE), both from the CoM, as ``send_columns`` columns of two arrows a row."""
    vectors = np.stack([wrench[:, :3] * FORCE_SCALE, wrench[:, 3:] * TORQUE_SCALE], axis=1)
    origins = np.repeat(com[:, None, :], 2, axis=1)
    columns = rr.Arrows3D.columns(vectors=vectors.reshape(-1, 3), origins=origins.reshape(-1, 3))
    return columns.partition(np.full(len(wrench), 2))
